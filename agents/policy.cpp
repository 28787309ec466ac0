#include "agents/policy.hpp"

#include <cmath>
#include <limits>

#include "engine/check.hpp"

namespace fedrl {

void softmax(const double* x, int n, double* out) {
  // Parameters can overflow under attack (lambda = n-1 grows the consensus geometrically).
  // A NaN makes the row uniform; +inf entries share the mass; -inf entries get none.
  bool nan = false;
  int pos_inf = 0;
  double mx = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (std::isnan(x[i])) nan = true;
    if (x[i] == std::numeric_limits<double>::infinity()) ++pos_inf;
    mx = std::max(mx, x[i]);
  }
  if (nan || mx == -std::numeric_limits<double>::infinity()) {
    for (int i = 0; i < n; ++i) out[i] = 1.0 / n;
    return;
  }
  if (pos_inf > 0) {
    for (int i = 0; i < n; ++i)
      out[i] = x[i] == std::numeric_limits<double>::infinity() ? 1.0 / pos_inf : 0.0;
    return;
  }
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    out[i] = std::exp(x[i] - mx);
    sum += out[i];
  }
  for (int i = 0; i < n; ++i) out[i] /= sum;
}

TabularSoftmaxPolicy::TabularSoftmaxPolicy(int num_states, int num_actions)
    : states_(num_states), actions_(num_actions) {
  FEDRL_CHECK(num_states > 0 && num_actions > 0);
  theta_ = Params::Zero(static_cast<Eigen::Index>(num_states) * num_actions);
}

Eigen::Index TabularSoftmaxPolicy::row_of(const Observation& obs) const {
  FEDRL_CHECK(obs.index >= 0 && obs.index < states_);
  return static_cast<Eigen::Index>(obs.index) * actions_;
}

void TabularSoftmaxPolicy::probabilities(const Observation& obs, Eigen::VectorXd& out) const {
  out.resize(actions_);
  softmax(theta_.data() + row_of(obs), actions_, out.data());
}

void TabularSoftmaxPolicy::accumulate_gradient(const Observation& obs, int action, double weight,
                                               double entropy_weight, Params& grad) const {
  double p[64];
  FEDRL_CHECK(actions_ <= 64);
  softmax(theta_.data() + row_of(obs), actions_, p);
  accumulate_gradient_from(p, obs, action, weight, entropy_weight, grad);
}

void TabularSoftmaxPolicy::accumulate_gradient_from(const double* p, const Observation& obs,
                                                    int action, double weight,
                                                    double entropy_weight, Params& grad) const {
  FEDRL_CHECK(action >= 0 && action < actions_);
  const Eigen::Index row = row_of(obs);
  // d log pi(a|s) / d theta[s, b] = 1{a == b} - p_b.
  for (int b = 0; b < actions_; ++b) grad[row + b] += weight * ((b == action ? 1.0 : 0.0) - p[b]);
  if (entropy_weight != 0.0) {
    // H = -sum p log p; dH/dtheta_b = -p_b (log p_b + H).
    double h = 0.0;
    for (int b = 0; b < actions_; ++b) h -= p[b] > 0 ? p[b] * std::log(p[b]) : 0.0;
    for (int b = 0; b < actions_; ++b) {
      const double lp = p[b] > 0 ? std::log(p[b]) : 0.0;
      grad[row + b] += entropy_weight * (-p[b] * (lp + h));
    }
  }
}

std::unique_ptr<Policy> TabularSoftmaxPolicy::clone() const {
  return std::make_unique<TabularSoftmaxPolicy>(*this);
}

}  // namespace fedrl
