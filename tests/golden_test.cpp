#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "analysis/summary.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/scenario.hpp"

using namespace fedrl;

namespace {
std::map<std::string, std::string> golden_values(const RunResult& r) {
  return {{"win_ratio", csv_number(r.win_ratio)},
          {"train_win_ratio", csv_number(r.train_win_ratio)},
          {"consensus_std", csv_number(r.consensus_std)},
          {"sim_time_seconds", csv_number(r.sim_time_seconds)},
          {"events", std::to_string(r.events)},
          {"messages", std::to_string(r.messages)},
          {"bytes", std::to_string(r.bytes)},
          {"fingerprint", r.fingerprint},
          {"params_fingerprint", r.params_fingerprint}};
}

void check_golden(const std::string& name) {
  const std::string dir = std::string(FEDRL_TEST_DIR) + "/golden/";
  const Scenario s = load_scenario(dir + name + ".toml", {});
  const auto got = golden_values(run_scenario(s));
  const std::string expected_path = dir + name + ".expected";
  if (std::getenv("FEDRL_UPDATE_GOLDEN") != nullptr) {
    std::ofstream f(expected_path);
    for (const auto& [k, v] : got) f << k << " = " << v << "\n";
    MESSAGE("rewrote " << expected_path);
    return;
  }
  std::ifstream f(expected_path);
  REQUIRE_MESSAGE(f.good(), "missing " << expected_path);
  std::map<std::string, std::string> want;
  std::string line;
  while (std::getline(f, line)) {
    const auto eq = line.find(" = ");
    if (eq != std::string::npos) want[line.substr(0, eq)] = line.substr(eq + 3);
  }
  for (const auto& [k, v] : want) {
    INFO(name << ": " << k);
    REQUIRE(got.count(k) == 1);
    CHECK(got.at(k) == v);
  }
  CHECK(want.size() == got.size());
}
}  // namespace

TEST_CASE("golden: small scenario metrics and fingerprints are pinned") { check_golden("small"); }
TEST_CASE("golden: a small honest federation's learning is pinned") { check_golden("honest"); }

TEST_CASE("determinism: the same scenario and seed give the same fingerprint twice") {
  const std::string path = std::string(FEDRL_TEST_DIR) + "/golden/small.toml";
  const Scenario s = load_scenario(path, {});
  const RunResult a = run_scenario(s);
  const RunResult b = run_scenario(s);
  CHECK(a.fingerprint == b.fingerprint);
  CHECK(a.params_fingerprint == b.params_fingerprint);
  const RunResult c = run_scenario(load_scenario(path, {"run.seed=8"}));
  CHECK(c.fingerprint != a.fingerprint);
  // Progress reporting slices the run; it must not change anything.
  const RunResult d = run_scenario(s, [](double) {});
  CHECK(d.fingerprint == a.fingerprint);
  CHECK(d.sim_time_seconds == a.sim_time_seconds);
}
