// ComA-FedRL's pieces (paper Alg. 2-3, SPEC section 4): the communication-interval update and
// the seeded derangement that assigns each agent another agent's policy to evaluate.
#pragma once

#include <vector>

namespace fedrl {

class Rng;

struct ComaConfig {
  int base_comm = 8;         // pre-train: cross-evaluate every base_comm episodes
  int wait_train = 600;      // pre-train length in episodes (no aggregation)
  int low_comm = 1;          // interval of an agent whose policy evaluates well
  int high_comm = 8;         // interval given to a newly flagged agent
  double r_th = -0.9;        // reward threshold of Alg. 3 (coma.r_th's default)
  int eval_episodes = 1;     // episodes per cross-evaluation
  bool eval_greedy = false;  // cross-evaluate with greedy actions (default: sampled)
  bool stale = false;        // also mix in the last parameters of agents that did not communicate
  int window = 0;            // average only the last `window` evaluations of an agent (0: all)
};

// Alg. 3 UpdateCommInt: for each agent j with mean cross-evaluated reward avg[j] (over all its
// evaluations, or the last cfg.window of them):
// avg >= r_th -> low_comm; below and comm != low_comm -> 2 * comm (at most INT_MAX); below and
// low -> high_comm.
// Agents with no evaluation yet keep their interval, and so do those with only[j] false (only:
// null means every agent).
void update_comm_intervals(const std::vector<std::vector<double>>& rewards, const ComaConfig& cfg,
                           std::vector<int>& comm, const std::vector<bool>* only = nullptr);

// A uniformly random derangement of 0..n-1 (perm[i] != i for all i), n >= 2.
std::vector<int> random_derangement(int n, Rng& rng);

}  // namespace fedrl
