#include "agents/learner.hpp"

#include <algorithm>
#include <cmath>

#include "engine/check.hpp"

namespace fedrl {

std::vector<double> discounted_returns(const Trajectory& traj, double gamma) {
  std::vector<double> g(traj.size());
  double acc = 0.0;
  for (std::size_t t = traj.size(); t-- > 0;) {
    acc = traj[t].reward + gamma * acc;
    g[t] = acc;
  }
  return g;
}

void Learner::gradient(const Policy& policy, const Trajectory& traj, Params& grad,
                       const std::vector<double>* probs) const {
  grad = Params::Zero(policy.num_params());
  add_gradient(policy, traj, 1.0, probs, grad);
}

void Learner::batch_gradient(const Policy& policy, const std::vector<Trajectory>& batch,
                             Params& grad) const {
  grad = Params::Zero(policy.num_params());
  // 1/B scales every weight: for B = 1 nothing is scaled, which changes no bit.
  const double scale = 1.0 / static_cast<double>(std::max<std::size_t>(batch.size(), 1));
  for (const Trajectory& traj : batch) add_gradient(policy, traj, scale, nullptr, grad);
}

void Learner::update_batch(Policy& policy, const std::vector<Trajectory>& batch) {
  thread_local Params grad;
  batch_gradient(policy, batch, grad);
  step(policy.params(), grad);
}

void Learner::add_gradient(const Policy& policy, const Trajectory& traj, double scale,
                           const std::vector<double>* probs, Params& grad) const {
  if (traj.empty()) return;
  std::vector<double> g = discounted_returns(traj, cfg_.gamma);
  if (cfg_.normalize_returns && g.size() > 1) {
    double mean = 0.0;
    for (double x : g) mean += x;
    mean /= static_cast<double>(g.size());
    double var = 0.0;
    for (double x : g) var += (x - mean) * (x - mean);
    const double sd = std::sqrt(var / static_cast<double>(g.size()));
    for (double& x : g) x = (x - mean) / (sd + 1e-8);
  }
  if (scale != 1.0)
    for (double& x : g) x *= scale;
  policy.accumulate_trajectory_gradient(traj, g.data(), cfg_.entropy, probs, grad);
}

void Learner::update(Policy& policy, const Trajectory& traj, const std::vector<double>* probs) {
  // One scratch gradient per thread serves every learner on it (no allocation per episode).
  thread_local Params grad;
  gradient(policy, traj, grad, probs);
  step(policy.params(), grad);
}

void Learner::apply(Params& theta, Params grad) { step(theta, grad); }

void Learner::step(Params& theta, Params& grad) {
  FEDRL_CHECK_EQ(theta.size(), grad.size());
  if (cfg_.clip_norm > 0.0) {
    const double norm = grad.norm();
    if (norm > cfg_.clip_norm) grad *= cfg_.clip_norm / norm;
  }
  if (cfg_.optimizer == Optimizer::kSgd) {
    theta += cfg_.learning_rate * grad;
    return;
  }
  const Eigen::Index n = theta.size();
  if (m_.size() != n) {
    m_ = Params::Zero(n);
    v_ = Params::Zero(n);
    reached_.assign(static_cast<std::size_t>((n + kBlock - 1) / kBlock), 0);
  }
  ++step_;
  const double b1 = cfg_.adam_beta1, b2 = cfg_.adam_beta2;
  const double c1 = 1.0 - std::pow(b1, static_cast<double>(step_));
  const double c2 = 1.0 - std::pow(b2, static_cast<double>(step_));
  const double lr = cfg_.learning_rate, eps = cfg_.adam_epsilon;
  // A coordinate no nonzero gradient has reached yet (a tabular state the agent never visited):
  // its gradient, m and v are all +0 (zeros added to +0 stay +0), so m and v stay +0 and the step
  // below is (lr * +0) / eps = lr * +0. Adding that is its whole update: the same bits, without
  // reading m and v or dividing. A block none of whose coordinates was reached takes that update;
  // a reached block takes the full formula on all its coordinates (the same bits for the ones not
  // reached); a full block is of fixed length, which the compiler vectorises.
  // That needs 0 / c1 = +0 and sqrt(0 / c2) + eps = eps > 0: c1, c2 and eps positive (betas in
  // [0, 1)); otherwise every coordinate takes the full formula.
  const bool skip_unreached = c1 > 0.0 && c2 > 0.0 && eps > 0.0;
  const double unreached_step = lr * 0.0;
  // One block (Eigen maps of kBlock or fewer coordinates): the same operations in the same order
  // on each coordinate.
  const auto update = [&](std::size_t block, auto tb, auto mb, auto vb, auto gb) {
    reached_[block] |= static_cast<unsigned char>((gb != 0.0).any());  // NaN counts as reached
    if (skip_unreached && reached_[block] == 0) {
      tb += unreached_step;
      return;
    }
    mb = b1 * mb + (1.0 - b1) * gb;
    vb = b2 * vb + (1.0 - b2) * gb * gb;
    tb += lr * (mb / c1) / ((vb / c2).sqrt() + eps);
  };
  using Full = Eigen::Map<Eigen::Array<double, kBlock, 1>>;
  using FullIn = Eigen::Map<const Eigen::Array<double, kBlock, 1>>;
  using Part = Eigen::Map<Eigen::ArrayXd>;
  using PartIn = Eigen::Map<const Eigen::ArrayXd>;
  for (Eigen::Index b0 = 0; b0 < n; b0 += kBlock) {
    const std::size_t block = static_cast<std::size_t>(b0 / kBlock);
    const Eigen::Index len = std::min(kBlock, n - b0);
    if (len == kBlock)
      update(block, Full(theta.data() + b0), Full(m_.data() + b0), Full(v_.data() + b0),
             FullIn(grad.data() + b0));
    else  // the last, partial block
      update(block, Part(theta.data() + b0, len), Part(m_.data() + b0, len),
             Part(v_.data() + b0, len), PartIn(grad.data() + b0, len));
  }
}

}  // namespace fedrl
