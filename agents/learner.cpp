#include "agents/learner.hpp"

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

void Learner::gradient(const Policy& policy, const Trajectory& traj, Params& grad) const {
  grad = Params::Zero(policy.num_params());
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
  for (std::size_t t = 0; t < traj.size(); ++t)
    policy.accumulate_gradient(traj[t].obs, traj[t].action, g[t], cfg_.entropy, grad);
}

void Learner::update(Policy& policy, const Trajectory& traj) {
  // One scratch gradient per thread serves every learner on it (no allocation per episode).
  thread_local Params grad;
  gradient(policy, traj, grad);
  step(policy.params(), grad);
}

void Learner::apply(Params& theta, Params grad) { step(theta, grad); }

void Learner::step(Params& theta, Params& grad) {
  FEDRL_CHECK_EQ(theta.size(), grad.size());
  if (cfg_.clip_norm > 0.0) {
    const double norm = grad.norm();
    if (norm > cfg_.clip_norm) grad *= cfg_.clip_norm / norm;
  }
  if (cfg_.optimizer == "sgd") {
    theta += cfg_.learning_rate * grad;
    return;
  }
  FEDRL_CHECK(cfg_.optimizer == "adam");
  if (m_.size() != theta.size()) {
    m_ = Params::Zero(theta.size());
    v_ = Params::Zero(theta.size());
    reached_.assign(static_cast<std::size_t>(theta.size()), false);
  }
  for (Eigen::Index i = 0; i < grad.size(); ++i)
    if (grad[i] != 0.0) reached_[static_cast<std::size_t>(i)] = true;  // NaN counts as reached
  ++step_;
  const double b1 = cfg_.adam_beta1, b2 = cfg_.adam_beta2;
  const double c1 = 1.0 - std::pow(b1, static_cast<double>(step_));
  const double c2 = 1.0 - std::pow(b2, static_cast<double>(step_));
  const double lr = cfg_.learning_rate, eps = cfg_.adam_epsilon;
  // A coordinate no nonzero gradient has reached yet (a tabular state the agent never visited):
  // its gradient, m and v are all +0 (zeros added to +0 stay +0), so m and v stay +0 and the step
  // below is (lr * +0) / eps = lr * +0. Adding that is its whole update: the same bits, without
  // reading m and v or dividing.
  // That needs 0 / c1 = +0 and sqrt(0 / c2) + eps = eps > 0: c1, c2 and eps positive (betas in
  // [0, 1)); otherwise every coordinate takes the full formula.
  const bool skip_unreached = c1 > 0.0 && c2 > 0.0 && eps > 0.0;
  const double unreached_step = lr * 0.0;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    if (skip_unreached && !reached_[static_cast<std::size_t>(i)]) {
      theta[i] += unreached_step;
      continue;
    }
    m_[i] = b1 * m_[i] + (1.0 - b1) * grad[i];
    v_[i] = b2 * v_[i] + (1.0 - b2) * grad[i] * grad[i];
    theta[i] += lr * (m_[i] / c1) / (std::sqrt(v_[i] / c2) + eps);
  }
}

}  // namespace fedrl
