// The server's own policy, for the strategies in which agents send gradient estimates (fedpg,
// fedpg_br; SPEC 12): one parameter vector theta that every agent samples with, moved by the
// server's optimizer (Adam with the strategy's learning rate, its state kept across rounds) with
// what the strategy makes of a round's gradients. fedpg_br's server also samples episodes itself,
// in its own environment, on its own device time.
#pragma once

#include <memory>
#include <vector>

#include "agents/learner.hpp"
#include "agents/policy.hpp"
#include "engine/rng.hpp"
#include "engine/time.hpp"
#include "envs/environment.hpp"
#include "federation/aggregators/aggregator.hpp"

namespace fedrl {

struct ServerPolicy {
  std::unique_ptr<Policy> policy;    // theta (the agents' initial parameters at the start)
  std::unique_ptr<Policy> anchor;    // fedpg_br: theta_0 of the round, for importance weights
  Learner optimizer;                 // the server's step: theta += Adam(lr, direction)
  Learner estimator;                 // the agents' GPOMDP (gamma, normalisation) for its own
  std::unique_ptr<Environment> env;  // its own environment (fedpg_br's inner loop)
  Rng rng;                           // its own stream: (seed, 0, "server.policy")
  const Aggregator* aggregator = nullptr;
  int max_steps = 0;
  Time step_time = 0;  // the server's device: time of one environment step
  long version = 0;    // optimizer steps taken
  int batch = 1;       // the episodes each agent samples in the next round
  ServerPolicy(LearnerConfig step, LearnerConfig estimate)
      : optimizer(std::move(step)), estimator(std::move(estimate)) {}
};

// What a server step did.
struct ServerStep {
  bool stepped = false;          // theta moved
  Time compute_time = 0;         // simulated time the server worked (its own episodes)
  long server_trajectories = 0;  // episodes the server sampled (fedpg_br: b N_t)
  bool filtered = false;         // the strategy judged every input: its exclusions are decisions
  std::vector<int> excluded;     // agents whose gradient the step left out
};

}  // namespace fedrl
