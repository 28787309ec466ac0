// A light reading of a SimGrid platform XML file, before SimGrid parses it: the start tags with
// their attributes and line numbers. SimGrid 3.32 aborts (xbt_die) on some errors it finds while
// building the platform, such as a link id declared twice, which no caller can catch; the simgrid
// model refuses those with a message naming the file and line first (network/README.md).
// Comments, <?...?> and <!...> are skipped; entities are not expanded.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace fedrl {

struct PlatformTag {
  std::string name;                          // "link", "host", "config", "prop", ...
  int line = 0;                              // of its '<'
  std::map<std::string, std::string> attrs;  // as written
  std::string attr(const std::string& k) const {
    auto it = attrs.find(k);
    return it == attrs.end() ? "" : it->second;
  }
};

// The start (and empty-element) tags of `xml`, in document order.
std::vector<PlatformTag> scan_platform_tags(const std::string& xml);

}  // namespace fedrl
