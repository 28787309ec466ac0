// REINFORCE with SGD or Adam (per agent; the optimizer state persists across rounds), optional
// entropy regularizer, return normalisation and gradient clipping by global norm. Over a batch of
// B episodes it is GPOMDP (SPEC 12): g = (1/B) sum_episodes sum_t grad log pi(a_t|s_t) w_t,
// w_t = sum_{u>=t} gamma^(u-t) r_u (standardised within each episode if normalize_returns), and
// one optimizer step per batch; B = 1 is REINFORCE with the return-to-go, step by episode.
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
  int batch = 1;  // episodes per update (GPOMDP over a batch; 1: an update per episode)
};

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
  // The GPOMDP gradient of a batch of episodes (the mean of their gradients), before clipping;
  // for one episode the same bits as gradient().
  void batch_gradient(const Policy& policy, const std::vector<Trajectory>& batch,
                      Params& grad) const;
  // Computes the batch gradient and applies one optimizer step to policy.params().
  void update_batch(Policy& policy, const std::vector<Trajectory>& batch);
  // Applies one optimizer step for a given ascent direction (clipping included).
  void apply(Params& theta, Params grad);

 private:
  void step(Params& theta, Params& grad);  // apply(); grad is clipped in place
  // Adds traj's gradient with every weight times `scale` to grad.
  void add_gradient(const Policy& policy, const Trajectory& traj, double scale,
                    const std::vector<double>* probs, Params& grad) const;

  LearnerConfig cfg_;
  Params m_, v_;
  // Adam: blocks of kBlock coordinates (in order) some nonzero gradient has reached in one of them.
  static constexpr Eigen::Index kBlock = 4;
  std::vector<unsigned char> reached_;
  long step_ = 0;
};

}  // namespace fedrl
