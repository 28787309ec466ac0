// Running one episode of a policy in an environment.
#pragma once

#include "agents/learner.hpp"
#include "agents/policy.hpp"
#include "envs/environment.hpp"

namespace fedrl {

class Rng;

struct EpisodeOutcome {
  double total_reward = 0.0;  // undiscounted cumulative reward
  int steps = 0;
  bool win = false;
  double progress = 0.0;  // Environment::progress() at the end
  int trajectories = 1;   // a batch's outcome: its episodes (the others are their means and sums)
};

// The outcome of a batch of episodes: the mean return, win ratio and progress, the total steps.
EpisodeOutcome batch_outcome(const std::vector<EpisodeOutcome>& episodes);

// Runs until the environment ends the episode or max_steps (> 0) steps were taken. Actions are
// sampled from the policy, or the most probable one if greedy (ties: the lowest index).
// Appends the transitions to `record` if it is not null, and each step's action probabilities
// (num_actions values a step) to `probs` if that is not null.
EpisodeOutcome run_episode(Environment& env, const Policy& policy, Rng& rng, bool greedy,
                           int max_steps, Trajectory* record, std::vector<double>* probs = nullptr);

}  // namespace fedrl
