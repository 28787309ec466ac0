// The command line of every fedrl command (cli/command_line.hpp): integers in their range, the
// one error style (the option named, what was expected, what was found), positional arguments.
#include "cli/command_line.hpp"

#include <doctest/doctest.h>

using namespace fedrl;

namespace {
CommandLine jobs_line() {
  CommandLine cl("sweep", "fedrl sweep SWEEP [--jobs N]", "a sweep");
  cl.value("jobs", "N", "a number", "worker threads").positional("sweep file", "a sweep file");
  return cl;
}

// The message of the UsageError that parsing `args` and reading --jobs in [1, 256] throws.
std::string jobs_error(const std::vector<std::string>& args) {
  CommandLine cl = jobs_line();
  try {
    cl.parse(args);
    cl.integer("jobs", 1, 256);
  } catch (const UsageError& e) {
    CHECK(e.command() == "sweep");
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("command line: an integer option within its bounds, both ends included") {
  CommandLine cl = jobs_line();
  REQUIRE(cl.parse({"s.toml", "--jobs", "256"}));
  CHECK(cl.integer("jobs", 1, 256) == 256);
  CHECK(cl.arguments() == std::vector<std::string>{"s.toml"});
  CommandLine one = jobs_line();
  REQUIRE(one.parse({"--jobs=1", "s.toml"}));
  CHECK(one.integer("jobs", 1, 256) == 1);
  CHECK(jobs_error({"s.toml", "--jobs", "0"}) ==
        "--jobs: expected an integer in [1, 256], found \"0\"");
  CHECK(jobs_error({"s.toml", "--jobs", "257"}) ==
        "--jobs: expected an integer in [1, 256], found \"257\"");
  CHECK(jobs_error({"s.toml", "--jobs", "2x"}) ==
        "--jobs: expected an integer in [1, 256], found \"2x\"");
  CHECK(jobs_error({"s.toml", "--jobs", "99999999999999999999"}) ==
        "--jobs: expected an integer in [1, 256], found \"99999999999999999999\"");
}

TEST_CASE("command line: a missing or a second positional argument, an unknown option") {
  CHECK(jobs_error({"--jobs", "2"}) != "");
  CHECK(jobs_error({"a.toml", "b.toml", "--jobs", "2"}).find("more than one sweep file") !=
        std::string::npos);
  CHECK(jobs_error({"a.toml", "--job", "2"}) != "");
}
