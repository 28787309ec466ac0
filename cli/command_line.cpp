#include "cli/command_line.hpp"

#include <fmt/core.h>

#include <charconv>
#include <iostream>
#include <limits>

#include "engine/input_error.hpp"

namespace fedrl {

namespace po = boost::program_options;

namespace {
// The hidden option that collects the positional arguments.
constexpr const char* kArguments = "fedrl-arguments";

// "--out" -> "out" (Boost names an option with its prefix in its errors).
std::string bare(const std::string& option) {
  const auto start = option.find_first_not_of('-');
  return start == std::string::npos ? option : option.substr(start);
}
}  // namespace

std::string usage_hint(const std::string& command) {
  return fmt::format("Try 'fedrl {}{}--help' for more information.", command,
                     command.empty() ? "" : " ");
}

CommandLine::CommandLine(std::string command, std::string synopsis, std::string about)
    : command_(std::move(command)),
      synopsis_(std::move(synopsis)),
      about_(std::move(about)),
      visible_("options") {
  visible_.add_options()("help,h", "print this help");
}

CommandLine& CommandLine::value(const char* name, const char* arg, const char* needs,
                                const char* help) {
  visible_.add_options()(name, po::value<std::string>()->value_name(arg), help);
  needs_[name] = needs;
  return *this;
}

CommandLine& CommandLine::values(const char* name, const char* arg, const char* needs,
                                 const char* help) {
  visible_.add_options()(name, po::value<std::vector<std::string>>()->value_name(arg), help);
  needs_[name] = needs;
  return *this;
}

CommandLine& CommandLine::flag(const char* name, const char* help) {
  visible_.add_options()(name, help);
  return *this;
}

CommandLine& CommandLine::positional(const char* what, const char* needs, bool many) {
  what_ = what;
  positional_needs_ = needs;
  many_ = many;
  return *this;
}

void CommandLine::fail(const std::string& message) const { throw UsageError(command_, message); }

bool CommandLine::parse(const std::vector<std::string>& args) {
  po::options_description all;
  all.add(visible_);
  all.add_options()(kArguments, po::value<std::vector<std::string>>());
  po::positional_options_description pos;
  pos.add(kArguments, -1);
  // No abbreviations: --q is not --quiet.
  const int style = po::command_line_style::unix_style & ~po::command_line_style::allow_guessing;
  try {
    po::store(po::command_line_parser(args).options(all).positional(pos).style(style).run(), vm_);
    po::notify(vm_);
  } catch (const po::unknown_option& e) {
    fail("unknown option " + e.get_option_name());
  } catch (const po::invalid_command_line_syntax& e) {
    const std::string name = e.get_option_name();
    const auto needs = needs_.find(bare(name));
    if (e.kind() == po::invalid_syntax::missing_parameter && needs != needs_.end())
      fail(fmt::format("{} needs {}", name, needs->second));
    if (e.kind() == po::invalid_syntax::extra_parameter)
      fail(fmt::format("{} takes no value", name));
    fail(e.what());
  } catch (const po::multiple_occurrences& e) {
    fail(fmt::format("{} given more than once", e.get_option_name()));
  } catch (const po::error& e) {
    fail(e.what());
  }
  if (vm_.count("help")) {
    print_help(std::cout);
    return false;
  }
  if (vm_.count(kArguments)) arguments_ = vm_[kArguments].as<std::vector<std::string>>();
  if (what_ == nullptr && !arguments_.empty())
    fail(fmt::format("unexpected argument '{}'", arguments_.front()));
  if (what_ != nullptr && arguments_.empty())
    fail(fmt::format("{} needs {}", command_, positional_needs_));
  if (what_ != nullptr && !many_ && arguments_.size() > 1)
    fail(fmt::format("more than one {} given ({}, {})", what_, arguments_[0], arguments_[1]));
  return true;
}

const std::string& CommandLine::get(const std::string& name) const {
  return vm_[name].as<std::string>();
}

std::vector<std::string> CommandLine::all(const std::string& name) const {
  return has(name) ? vm_[name].as<std::vector<std::string>>() : std::vector<std::string>{};
}

std::int64_t CommandLine::integer(const std::string& name, std::int64_t lo, std::int64_t hi) const {
  const std::string& text = get(name);
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec == std::errc() && end == text.data() + text.size() && v >= lo && v <= hi) return v;
  const std::string expected = hi == std::numeric_limits<std::int64_t>::max()
                                   ? fmt::format("an integer >= {}", lo)
                                   : fmt::format("an integer in [{}, {}]", lo, hi);
  fail(input_message("--" + name, 0, "", expected, fmt::format("\"{}\"", text)));
}

void CommandLine::print_help(std::ostream& os) const {
  os << fmt::format("usage: {}\n{}\n\n", synopsis_, about_) << visible_;
}

}  // namespace fedrl
