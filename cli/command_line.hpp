// The options of one `fedrl` command, parsed with Boost.Program_options, and the one error style
// of every command: `fedrl: MESSAGE`, a hint to the command's --help, exit code 2.
#pragma once

#include <boost/program_options.hpp>
#include <cstdint>
#include <map>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fedrl {

// A mistake on the command line (an unknown option, a missing value, a bad number, a missing or
// extra argument). `command` is the command whose --help the hint names ("" for fedrl itself).
class UsageError : public std::runtime_error {
 public:
  UsageError(std::string command, const std::string& message)
      : std::runtime_error(message), command_(std::move(command)) {}
  const std::string& command() const { return command_; }

 private:
  std::string command_;
};

// "Try 'fedrl CMD --help' for more information." (CMD omitted for "").
std::string usage_hint(const std::string& command);

class CommandLine {
 public:
  // `synopsis`: the usage line without "usage: "; `about`: what the command does.
  CommandLine(std::string command, std::string synopsis, std::string about);

  // An option with one value: `arg` names it in --help, `needs` says what a missing value
  // should have been ("--out needs a directory").
  CommandLine& value(const char* name, const char* arg, const char* needs, const char* help);
  // The same, repeatable: every occurrence is kept, in order.
  CommandLine& values(const char* name, const char* arg, const char* needs, const char* help);
  CommandLine& flag(const char* name, const char* help);
  // Positional arguments: `what` names one in messages ("scenario"), `needs` what is missing
  // ("a scenario file"); `many` allows more than one. Without this call there are none.
  CommandLine& positional(const char* what, const char* needs, bool many = false);

  // Parses `args` (the words after the command). Throws UsageError. On --help prints the help to
  // stdout and returns false; the positional arguments are checked only without --help.
  bool parse(const std::vector<std::string>& args);

  bool has(const std::string& name) const { return vm_.count(name) > 0; }
  const std::string& get(const std::string& name) const;
  std::vector<std::string> all(const std::string& name) const;  // a repeatable option's values
  const std::vector<std::string>& arguments() const { return arguments_; }

  // The value of `name` as an integer in [lo, hi]; a UsageError naming the option otherwise.
  std::int64_t integer(const std::string& name, std::int64_t lo, std::int64_t hi) const;

  void print_help(std::ostream& os) const;

 private:
  [[noreturn]] void fail(const std::string& message) const;
  std::string command_, synopsis_, about_;
  boost::program_options::options_description visible_;
  std::map<std::string, std::string> needs_;
  const char* what_ = nullptr;
  const char* positional_needs_ = nullptr;
  bool many_ = false;
  boost::program_options::variables_map vm_;
  std::vector<std::string> arguments_;
};

}  // namespace fedrl
