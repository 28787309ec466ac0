// Bad user input: a message naming the file, line and key, what was expected and what was
// found. The command line prints it and exits with code 2, having written nothing.
#pragma once

#include <stdexcept>
#include <string>

namespace fedrl {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "FILE:LINE" (":LINE" omitted if LINE <= 0).
std::string input_location(const std::string& file, int line);
// "FILE:LINE: KEY: expected EXPECTED, found FOUND" (LINE omitted if <= 0, KEY if empty).
std::string input_message(const std::string& file, int line, const std::string& key,
                          const std::string& expected, const std::string& found);

}  // namespace fedrl
