#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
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
  const std::string dir = std::string(FEDRL_TEST_DATA_DIR) + "/golden/";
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

TEST_CASE("golden: small scenario metrics and fingerprints are pinned") {
  check_golden("small");
  // It is a run that learns (under attack, thanks to the median): the pinned figures are not
  // those of a federation that wins nothing.
  const RunResult r =
      run_scenario(load_scenario(std::string(FEDRL_TEST_DATA_DIR) + "/golden/small.toml", {}));
  CHECK(r.win_ratio > 0.5);
  CHECK(r.train_win_ratio > 0.2);
}
TEST_CASE("golden: a small honest federation's learning is pinned") { check_golden("honest"); }

TEST_CASE("determinism: the same scenario and seed give the same fingerprint twice") {
  const std::string path = std::string(FEDRL_TEST_DATA_DIR) + "/golden/small.toml";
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

TEST_CASE("golden: defense.aggregator = mean is the paper's smoothing average, bit for bit") {
  // The fingerprints of the runs before the server's rule became a component: small.toml as it
  // was then (lr 1.25, no return normalisation, the mean), and the paper GridWorld FedRL run on
  // seed 1 (docs/paper.md).
  const std::string dir = std::string(FEDRL_TEST_DATA_DIR) + "/golden/";
  const RunResult small = run_scenario(
      load_scenario(dir + "small.toml", {"defense.aggregator=\"mean\"", "defense.scope=others",
                                         "learner.lr=1.25", "learner.normalize_returns=false"}));
  CHECK(small.fingerprint == "ba1cb8d62b21886906f0702610ce2756");
  const RunResult paper =
      run_scenario(load_scenario(data_root() + "/scenarios/paper/gridworld-fedrl.toml",
                                 {"defense.aggregator=mean", "defense.scope=others"}));
  CHECK(paper.fingerprint == "be3de7ebbd45e986b0323bf38091c507");
  // Async rounds answer through the same rule (its one-reply form), deadline rounds' late
  // updates too.
  const RunResult async = run_scenario(load_scenario(
      data_root() + "/scenarios/examples/straggler-async.toml", {"defense.aggregator=mean"}));
  CHECK(async.fingerprint == "b58dc96089de3e4d54215674394d0478");
  const RunResult late = run_scenario(load_scenario(
      data_root() + "/scenarios/examples/straggler-deadline.toml", {"defense.aggregator=mean"}));
  CHECK(late.late_updates > 0);
  CHECK(late.fingerprint == "f8de2fa555e239a4915c9d70deb669e6");
}
