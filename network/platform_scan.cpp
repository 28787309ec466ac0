#include "network/platform_scan.hpp"

#include <cctype>

namespace fedrl {

std::vector<PlatformTag> scan_platform_tags(const std::string& x) {
  std::vector<PlatformTag> out;
  int line = 1;
  std::size_t i = 0;
  const std::size_t n = x.size();
  // Moves i to just after `end` (or to the end of the text), counting lines.
  auto skip_past = [&](const char* end) {
    const std::size_t at = x.find(end, i);
    const std::size_t stop = at == std::string::npos ? n : at + std::char_traits<char>::length(end);
    for (; i < stop; ++i) line += x[i] == '\n' ? 1 : 0;
  };
  auto name_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == ':' ||
           c == '.';
  };
  auto skip_space = [&] {
    for (; i < n && std::isspace(static_cast<unsigned char>(x[i])); ++i) line += x[i] == '\n';
  };
  while (i < n) {
    if (x[i] == '\n') ++line;
    if (x[i] != '<') {
      ++i;
      continue;
    }
    if (x.compare(i, 4, "<!--") == 0) {
      skip_past("-->");
      continue;
    }
    if (i + 1 < n && (x[i + 1] == '?' || x[i + 1] == '!' || x[i + 1] == '/')) {
      skip_past(">");
      continue;
    }
    PlatformTag t;
    t.line = line;
    ++i;
    while (i < n && name_char(x[i])) t.name += x[i++];
    for (;;) {
      skip_space();
      if (i >= n || x[i] == '>' || x[i] == '/') break;
      std::string key;
      while (i < n && name_char(x[i])) key += x[i++];
      if (key.empty()) {  // not well formed: leave it to SimGrid's parser
        ++i;
        continue;
      }
      skip_space();
      if (i >= n || x[i] != '=') continue;
      ++i;
      skip_space();
      if (i >= n || (x[i] != '"' && x[i] != '\'')) continue;
      const char q = x[i++];
      std::string value;
      for (; i < n && x[i] != q; ++i) {
        line += x[i] == '\n';
        value += x[i];
      }
      ++i;
      t.attrs[key] = value;
    }
    skip_past(">");
    if (!t.name.empty()) out.push_back(std::move(t));
  }
  return out;
}

}  // namespace fedrl
