// REINFORCE with SGD or Adam (per agent; the optimizer state persists across rounds), optional
// entropy regularizer, return normalisation and gradient clipping by global norm.
#pragma once

#include <string>
#include <vector>

#include "agents/policy.hpp"
#include "envs/environment.hpp"

namespace fedrl {

enum class Optimizer { kSgd, kAdam };  // learner.optimizer

struct LearnerConfig {
  Optimizer optimizer = Optimizer::kAdam;
  double learning_rate = 0.2;
  double gamma = 0.95;
  double entropy = 0.0;    // weight of the entropy bonus
  double clip_norm = 0.0;  // 0: no clipping
  bool normalize_returns = false;
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_epsilon = 1e-8;
};

struct Transition {
  Observation obs;
  int action;
  double reward;
};
using Trajectory = std::vector<Transition>;

// Discounted returns G_t = sum_{u>=t} gamma^{u-t} r_u.
std::vector<double> discounted_returns(const Trajectory& traj, double gamma);

class Learner {
 public:
  explicit Learner(LearnerConfig cfg) : cfg_(std::move(cfg)) {}
  const LearnerConfig& config() const { return cfg_; }
  // The REINFORCE gradient (ascent direction) of the episode, before clipping. `probs`, if not
  // null, holds the policy's action probabilities at each step's observation as it computes them
  // now (run_episode records them when this policy acted): the same gradient, without computing
  // them again.
  void gradient(const Policy& policy, const Trajectory& traj, Params& grad,
                const std::vector<double>* probs = nullptr) const;
  // Computes the gradient and applies one optimizer step to policy.params().
  void update(Policy& policy, const Trajectory& traj, const std::vector<double>* probs = nullptr);
  // Applies one optimizer step for a given ascent direction (clipping included).
  void apply(Params& theta, Params grad);

 private:
  void step(Params& theta, Params& grad);  // apply(); grad is clipped in place

  LearnerConfig cfg_;
  Params m_, v_;
  // Adam: blocks of kBlock coordinates (in order) some nonzero gradient has reached in one of them.
  static constexpr Eigen::Index kBlock = 4;
  std::vector<unsigned char> reached_;
  long step_ = 0;
};

}  // namespace fedrl
