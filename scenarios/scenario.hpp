// A typed, validated scenario built from a ParamSet (scenario file + overrides). Everything that
// can be checked before a run starts is checked here, so a bad input fails with exit code 2
// before anything is written.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agents/aggregator.hpp"
#include "agents/attack.hpp"
#include "agents/cnn_policy.hpp"
#include "agents/coma.hpp"
#include "agents/detector.hpp"
#include "agents/learner.hpp"
#include "network/network_spec.hpp"
#include "scenarios/autonav/autonav.hpp"
#include "scenarios/gridworld/gridworld.hpp"
#include "scenarios/params.hpp"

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
  int n_agents = 12;
  std::string strategy, rounds, alpha_schedule;
  double alpha_t = 100;
  double alpha_min = 0;          // floor of the alpha schedule (0: 1/m)
  double aggregation_time = 0;   // s
  double deadline = 1.0;         // s
  double reply_timeout = 0.0;    // s
  double barrier_timeout = 0.0;  // s; 0: see barrier_timeout_effective()
  ComaConfig coma;
  double init_value = 0;
  std::string env_kind;
  std::vector<std::shared_ptr<const Maze>> mazes;  // per agent (gridworld; one per file)
  std::vector<FloorPlan> floorplans;               // per agent (autonav)
  AutoNavConfig autonav;                           // autonav
  CnnConfig cnn;                                   // autonav: the policy network
  int max_steps = 100;
  LearnerConfig learner;
  std::vector<double> step_time, update_time;  // per agent, s
  NetworkSpec network;
  std::vector<AdversarySpec> adversaries;
  // Not a scenario key: threads for the agents' episodes (Simulation::set_workers), set by
  // `fedrl run --jobs`. No result depends on it.
  int threads = 1;
  AggregatorConfig aggregator;  // [defense]
  DetectorConfig detector;      // [defense]: defense.detector and its keys
  std::string response = "exclude";
  int eval_every = 0;

  bool is_adversary(int agent) const;
  // The barrier timeout the federation uses: federation.barrier_timeout, or if it is 0 the reply
  // timeout under a lossy transport (a barrier that lost a message would wait forever), else none.
  double barrier_timeout_effective() const;
  // Whether the run flags agents: a detector, or ComA's Alg. 3.
  bool detects() const { return detector.name != "none" || strategy == "coma"; }
  // The same scenario with every agent honest (the p_sa twin): no adversary, and every
  // adversary.* key at its default, so that twins of scenarios that differ only in their
  // adversaries are the same configuration (a sweep computes them once).
  Scenario honest_twin() const;
};

// Throws InputError for a value that is valid alone but not with the others (an adversary index
// outside [0, n_agents), a list whose length is neither 1 nor the number of entries, ...).
Scenario build_scenario(const ParamSet& params);
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides);

// Builds the [network] part (scenarios/params_network.cpp); throws InputError.
NetworkSpec build_network_spec(const ParamSet& params, int n_agents);
// Throws InputError unless a message of `max_bytes` crosses every link of `n` (its slowest draw:
// the largest latency and jitter, the smallest bandwidth) within the clock's range.
void check_transfer_times(const ParamSet& params, const NetworkSpec& n, std::uint64_t max_bytes);

// Builds the [autonav] part (scenarios/params_autonav.cpp) into s; throws InputError.
void build_autonav(const ParamSet& params, Scenario& s);

// A data file named in a scenario: a shipped name ("maze03": shipped_dir/maze03.txt under
// data_root()), or a path relative to the scenario file's directory, or absolute.
std::string resolve_data_file(const ParamSet& p, const std::string& entry,
                              const std::string& shipped_dir);

// Where shipped data (mazes, floor plans) is found: $FEDRL_DATA if set, else PREFIX/share/fedrl
// for an installed PREFIX/bin/fedrl, else the source tree.
std::string data_root();

}  // namespace fedrl
