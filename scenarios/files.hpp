// Small helpers for the data files scenarios refer to.
#pragma once

#include <string>

namespace fedrl {

// "dir/name.ext" -> "name".
inline std::string file_stem(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string s = slash == std::string::npos ? path : path.substr(slash + 1);
  const auto dot = s.find_last_of('.');
  return dot == std::string::npos ? s : s.substr(0, dot);
}

}  // namespace fedrl
