// Small helpers for the data files scenarios refer to.
#pragma once

#include <fstream>
#include <iterator>
#include <optional>
#include <string>

namespace fedrl {

// "dir/name.ext" -> "name".
inline std::string file_stem(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string s = slash == std::string::npos ? path : path.substr(slash + 1);
  const auto dot = s.find_last_of('.');
  return dot == std::string::npos ? s : s.substr(0, dot);
}

// The whole file as bytes; nullopt if it cannot be opened.
inline std::optional<std::string> read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return std::nullopt;
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace fedrl
