#include "engine/input_error.hpp"

#include <fmt/core.h>

namespace fedrl {

std::string input_location(const std::string& file, int line) {
  return line > 0 ? fmt::format("{}:{}", file, line) : file;
}

std::string input_message(const std::string& file, int line, const std::string& key,
                          const std::string& expected, const std::string& found) {
  return fmt::format("{}: {}{}expected {}, found {}", input_location(file, line), key,
                     key.empty() ? "" : ": ", expected, found);
}

}  // namespace fedrl
