// A typed, validated scenario built from a ParamSet (scenario file + overrides). Everything that
// can be checked before a run starts is checked here, so a bad input fails with exit code 2
// before anything is written. The federation's configuration is built here once, in the form
// the federation takes it (FederationConfig); the task (env.kind) and the components read their
// own keys (envs/task.hpp, engine/registry.hpp).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "engine/params.hpp"
#include "envs/task.hpp"
#include "federation/federation.hpp"
#include "network/network_spec.hpp"
#include "scenarios/memory.hpp"

namespace fedrl {

struct AdversarySpec {
  int agent = 0;
  AttackConfig attack;
  int start_episode = 1;
  bool fake_eval = true;
  double fake_eval_reward = -1.0;
  bool estimate_own = false;  // adversary.before_exchange = "own"
};

struct Scenario {
  ParamSet params;  // the resolved parameters, written into every output
  std::string name;
  std::uint64_t seed = 1;
  int episodes = 1000;
  int eval_episodes = 100;
  bool eval_greedy = false;
  bool baseline = false;
  bool events = false;
  double target_win_ratio = 0.8;
  int target_window = 20;
  double target_return = 475.0;
  int curve_every = 0;  // rounds between the learning curve's points (0: none)
  int curve_episodes = 10;
  int n_agents = 12;
  std::string env_kind;
  std::shared_ptr<const Task> task;            // the environments (env.kind)
  FederationConfig federation;                 // rounds, timing, the learner and the server's rules
  std::vector<double> step_time, update_time;  // per agent, s
  NetworkSpec network;
  std::vector<AdversarySpec> adversaries;
  // Not a scenario key: threads for the agents' episodes (Simulation::set_workers), set by
  // `fedrl run --jobs`. No result depends on it.
  int threads = 1;

  explicit Scenario(ParamSet p) : params(std::move(p)) {}
  bool is_adversary(int agent) const;
  int max_steps() const { return federation.max_steps; }
  // Whether the strategy itself flags agents from cross-evaluations (ComA's Alg. 3).
  bool strategy_flags_agents() const;
  // Whether it sets the intervals itself from cross-evaluations it runs (ComA).
  bool strategy_sets_intervals() const;
  // Whether the run flags agents: a detector, or the strategy's own rule.
  bool detects() const { return federation.detector.name != "none" || strategy_flags_agents(); }
  // The same scenario with every agent honest (the p_sa twin): no adversary, and every
  // adversary.* key at its default, so that twins of scenarios that differ only in their
  // adversaries are the same configuration (a sweep computes them once).
  Scenario honest_twin() const;
};

// Throws InputError for a value that is valid alone but not with the others (an adversary index
// outside [0, n_agents), a list whose length is neither 1 nor the number of entries, ...).
Scenario build_scenario(const ParamSet& params);
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides);

// What one run of `s` needs at its peak (with its honest twin, if it has one):
// scenarios/memory.hpp, and the formulas in docs/inputs.md, "Memory". build_scenario checks it
// against the limit.
MemoryEstimate run_memory(const Scenario& s);

// The input files a configuration names (traces, platform, the task's mazes or floor plans), as
// (key, resolved path), in key order.
std::vector<std::pair<std::string, std::string>> input_files(const ParamSet& p);

// A digest of the resolved configuration (every key's value) and of the contents of every input
// file it names (input_files): equal for equal scenarios on equal files. A finished sweep run's
// row.csv carries it, so a rerun reuses only runs whose configuration and files are unchanged,
// and a merge refuses to mix runs made with two versions of a trace; a worker process checks
// with it that it rebuilt the scenario it was asked for.
std::string config_hash(const ParamSet& p);

}  // namespace fedrl
