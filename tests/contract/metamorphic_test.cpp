// Metamorphic relations: configurations that must change nothing. Each relation runs on several
// scenarios (FedRL on GridWorld under AdAMInG and honest, ComA-FedRL under async rounds,
// FedPG-BR on CartPole) and seeds, and compares the fingerprints (the ordered event trace and
// the final parameters) bit for bit where the event flow is the same, or the learning outcome
// where only rounding differs. Each relation is stated in its test's name.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "envs/task.hpp"
#include "experiments/runner.hpp"
#include "experiments/sweep.hpp"
#include "scenarios/scenario.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
struct Case {
  const char* name;
  const char* path;  // a shipped scenario
};

// Shortened shipped scenarios (their [run] section's episodes overridden), each on an analytic
// network with 10 ms links so that timeouts, deadlines and delays have something to act on.
std::vector<Case> cases() {
  return {
      {"fedrl-adaming", "scenarios/paper/gridworld-adaming.toml"},
      {"fedrl-honest", "scenarios/paper/gridworld-fedrl.toml"},
      {"coma-async", "scenarios/paper/gridworld-coma-adaming.toml"},
      {"fedpg-br", "scenarios/fedpg/cartpole.toml"},
  };
}

std::vector<std::string> base_sets(const Case& c, int seed) {
  std::vector<std::string> v = {"run.seed=" + std::to_string(seed), "run.baseline=false",
                                "network.model=\"analytic\"", "network.latency=[\"0.01\"]"};
  const std::string name = c.name;
  if (name == "fedpg-br") {
    v.push_back("run.episodes=20");
    v.push_back("adversary.agents=[0, 1, 2]");
    v.push_back("adversary.attack=sign_flip");
    v.push_back("adversary.lambda=2.5");
  } else if (name == "coma-async") {
    v.push_back("run.episodes=400");
    v.push_back("federation.rounds=\"async\"");
  } else {
    v.push_back("run.episodes=300");
  }
  return v;
}

Scenario scenario(const Case& c, int seed, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> sets = base_sets(c, seed);
  sets.insert(sets.end(), extra.begin(), extra.end());
  return load_scenario(data_root() + "/" + c.path, sets);
}

RunResult run_with(const Case& c, int seed, const std::vector<std::string>& extra) {
  return run_once(scenario(c, seed, extra));
}

// The relation holds for every case and seed: the same fingerprint.
void same_bits(const std::vector<std::string>& a, const std::vector<std::string>& b,
               const std::vector<std::string>& only = {}) {
  for (const Case& c : cases()) {
    if (!only.empty() && std::find(only.begin(), only.end(), c.name) == only.end()) continue;
    for (int seed : {1, 2}) {
      CAPTURE(std::string(c.name));
      CAPTURE(seed);
      const RunResult x = run_with(c, seed, a), y = run_with(c, seed, b);
      CHECK(x.fingerprint == y.fingerprint);
      CHECK(x.params_fingerprint == y.params_fingerprint);
    }
  }
}
}  // namespace

TEST_CASE(
    "metamorphic: a lossy transport that loses nothing, with timeouts longer than any "
    "round, is the reliable transport") {
  // (A lossy transport needs deadline or async rounds: every case runs async.)
  same_bits({"federation.rounds=\"async\""},
            {"federation.rounds=\"async\"", "network.transport=\"lossy\"", "network.loss=[0.0]",
             "federation.reply_timeout=1e6", "federation.barrier_timeout=1e6"});
}

TEST_CASE(
    "metamorphic: a lossy transport that loses nothing, with its default barrier, is the "
    "reliable transport under the same reply timeout, however short") {
  // The barrier's default under the lossy transport waits until no update or report can still
  // arrive, never for the reply timeout: with nothing lost it never closes early. A reply timeout
  // shorter than a cross-evaluation (0.05 s) desynchronises the agents; rounds then stop waiting
  // for an agent that skipped them or has finished, under either transport. (It used to close
  // after the reply timeout: 60% false alarms against 9% on ComA's seed 1.)
  // ComA's whole run (its cross-evaluations after pre-train are where rounds went astray).
  for (const char* timeout : {"federation.reply_timeout=0.05", "federation.reply_timeout=1.0"})
    same_bits({"run.episodes=1000", timeout},
              {"run.episodes=1000", timeout, "network.transport=\"lossy\"", "network.loss=[0.0]"},
              {"coma-async"});
}

TEST_CASE("metamorphic: deadline rounds with a deadline longer than any round are sync rounds") {
  // ComA's case runs async rounds of its own: the relation is for the others.
  same_bits({"federation.rounds=\"sync\""},
            {"federation.rounds=\"deadline\"", "federation.deadline=1e6"},
            {"fedrl-adaming", "fedrl-honest", "fedpg-br"});
}

TEST_CASE(
    "metamorphic: an analytic network of zero latency and unbounded bandwidth is the ideal "
    "network") {
  same_bits({"network.model=\"ideal\""},
            {"network.latency=[\"0\"]", "network.bandwidth=[\"1e300\"]"});
}

TEST_CASE("metamorphic: a detector whose threshold cannot be reached is no detector") {
  // The flags never change, so neither do the rounds: the same bits.
  same_bits({"defense.detector=\"none\""}, {"defense.detector=\"cusum\"", "defense.cusum_h=1e300"},
            {"fedrl-adaming", "fedrl-honest"});
}

TEST_CASE(
    "metamorphic: an adversary whose attack starts after the run's last episode is an "
    "honest agent") {
  for (int seed : {1, 2, 3}) {
    CAPTURE(seed);
    const Case c = cases()[1];  // FedRL, honest
    const RunResult honest = run_with(c, seed, {});
    const RunResult late = run_with(
        c, seed,
        {"adversary.agents=[3]", "adversary.attack=adaming", "adversary.start_episode=[301]"});
    CHECK(honest.fingerprint == late.fingerprint);
    // An attack that does start changes the run (the relation could fail).
    const RunResult early = run_with(
        c, seed,
        {"adversary.agents=[3]", "adversary.attack=adaming", "adversary.start_episode=[300]"});
    CHECK(honest.fingerprint != early.fingerprint);
  }
}

TEST_CASE("metamorphic: an empty adversary list is the honest scenario") {
  // gridworld-adaming.toml differs from gridworld-fedrl.toml in its comments, name, twin and
  // [adversary]; without adversaries (and its twin) it is the same run.
  for (int seed : {1, 2, 3}) {
    CAPTURE(seed);
    const RunResult honest = run_with(cases()[1], seed, {});
    const RunResult empty = run_with(cases()[0], seed, {"adversary.agents=[]"});
    CHECK(honest.fingerprint == empty.fingerprint);
    CHECK(honest.params_fingerprint == empty.params_fingerprint);
    CHECK(run_with(cases()[0], seed, {}).fingerprint != honest.fingerprint);
  }
  // (No shipped attack is the identity at some lambda: adaming and ipm share multiples of the
  // honest mean, sign_flip at 0 resends the last reply, noise needs sigma > 0.)
}

TEST_CASE("metamorphic: a sweep run whole and its three shards merged give the same tables") {
  test::TempDir dir;
  const std::string sweep = dir.file(
      "sweep.toml", "scenario = \"" + data_root() +
                        "/scenarios/paper/gridworld-adaming.toml\"\nseeds = [1, 2]\n[set]\n"
                        "\"run.episodes\" = 60\n\"run.baseline\" = true\n[grid]\n"
                        "\"adversary.lambda\" = [0.5, 1.0, 2.0]\n");
  const SweepPlan plan = load_sweep(sweep);
  SweepOptions whole;
  whole.jobs = 2;
  whole.quiet = true;
  whole.out = (dir.path / "whole").string();
  CHECK(run_sweep(plan, whole) == 6);
  SweepOptions part = whole;
  part.out = (dir.path / "sharded").string();
  part.shards = 3;
  int ran = 0;
  for (part.shard = 0; part.shard < 3; ++part.shard) ran += run_sweep(plan, part);
  CHECK(ran == 6);
  part.shards = 0;
  part.shard = 0;
  CHECK(merge_sweep(plan, part) == 0);
  auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  for (const char* table : {"results.csv", "aggregate.csv"}) {
    CAPTURE(table);
    const std::string a = read(dir.path / "whole" / table), b = read(dir.path / "sharded" / table);
    CHECK(a.size() > 100);
    CHECK(a == b);
  }
}

TEST_CASE("metamorphic: trimmed_mean with f = 0 is the mean, within rounding") {
  // It sorts each coordinate before summing, so the last bits differ; what is learnt does not.
  for (int seed : {1, 2, 3}) {
    CAPTURE(seed);
    const Case c = cases()[1];
    const RunResult mean = run_with(c, seed, {"defense.aggregator=\"mean\""});
    const RunResult tm = run_with(c, seed, {"defense.aggregator=\"trimmed_mean\"", "defense.f=0"});
    CHECK(tm.win_ratio == doctest::Approx(mean.win_ratio).epsilon(1e-9));
    CHECK(tm.train_win_ratio == doctest::Approx(mean.train_win_ratio).epsilon(0.02));
    CHECK(tm.consensus_norm == doctest::Approx(mean.consensus_norm).epsilon(1e-6));
  }
}

TEST_CASE("metamorphic: one worker thread and several give the same bits") {
  for (const Case& c : cases())
    for (int seed : {1, 2}) {
      CAPTURE(std::string(c.name));
      CAPTURE(seed);
      Scenario s = scenario(c, seed);
      s.threads = 1;
      const RunResult one = run_once(s);
      s.threads = 3;
      CHECK(run_once(s).fingerprint == one.fingerprint);
    }
}
