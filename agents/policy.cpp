#include "agents/policy.hpp"

#include <algorithm>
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

std::optional<PolicyDisagreement> policy_disagreement(const std::vector<const Params*>& ps,
                                                      const Params& initial, int actions) {
  FEDRL_CHECK(actions > 0 && initial.size() % actions == 0);
  const Eigen::Index states = initial.size() / actions;
  if (ps.size() < 2) return std::nullopt;
  for (const Params* p : ps) FEDRL_CHECK_EQ(p->size(), initial.size());
  // Per state and action, the sum over pairs of |p_a - q_a| from the sorted values: with
  // v_0 <= ... <= v_{n-1}, sum_{i<j} (v_j - v_i) = sum_{k=1}^{n-1} (v_k - v_{k-1}) k (n - k). Each
  // term is >= 0 (no cancellation; identical policies give exactly 0), and the cost is
  // O(n log n) per state instead of the n (n - 1) / 2 pairs.
  const std::size_t n = ps.size();
  const double pairs = 0.5 * static_cast<double>(n) * static_cast<double>(n - 1);
  Eigen::MatrixXd pi(actions, static_cast<Eigen::Index>(n));
  std::vector<double> v(n);
  double total = 0.0;
  int visited = 0;
  for (Eigen::Index st = 0; st < states; ++st) {
    const Eigen::Index row = st * actions;
    bool changed = false;
    for (const Params* p : ps)
      changed = changed || p->segment(row, actions) != initial.segment(row, actions);
    if (!changed) continue;
    ++visited;
    for (std::size_t a = 0; a < n; ++a)
      softmax(ps[a]->data() + row, actions, pi.col(static_cast<Eigen::Index>(a)).data());
    double sum = 0.0;
    for (int act = 0; act < actions; ++act) {
      bool nan = false;
      for (std::size_t k = 0; k < n; ++k) {
        v[k] = pi(act, static_cast<Eigen::Index>(k));
        nan = nan || std::isnan(v[k]);
      }
      if (nan) {  // overflowed parameters: no order to sort by, and no distance
        sum = std::numeric_limits<double>::quiet_NaN();
        break;
      }
      std::sort(v.begin(), v.end());
      for (std::size_t k = 1; k < n; ++k)
        sum += (v[k] - v[k - 1]) * (static_cast<double>(k) * static_cast<double>(n - k));
    }
    total += 0.5 * sum / pairs;
  }
  if (visited == 0) return std::nullopt;
  return PolicyDisagreement{total / visited, visited};
}

std::optional<Policy::Population> TabularSoftmaxPolicy::population(
    const std::vector<const Params*>& ps, const Params& initial) const {
  const auto d = policy_disagreement(ps, initial, actions_);
  if (!d) return std::nullopt;
  return Population{d->mean_tv, d->visited_states};
}

void Policy::accumulate_trajectory_gradient(const Trajectory& traj, const double* weights,
                                            double entropy_weight, const std::vector<double>* probs,
                                            Params& grad) const {
  if (traj.empty()) return;
  FEDRL_CHECK(probs == nullptr || probs->size() % traj.size() == 0);
  const std::size_t stride = probs != nullptr ? probs->size() / traj.size() : 0;  // actions
  for (std::size_t t = 0; t < traj.size(); ++t) {
    const Transition& x = traj[t];
    if (action_dim() > 0)
      accumulate_gradient_continuous(x.obs, x.value.data(), weights[t], grad);
    else if (probs != nullptr)
      accumulate_gradient_from(probs->data() + t * stride, x.obs, x.action, weights[t],
                               entropy_weight, grad);
    else
      accumulate_gradient(x.obs, x.action, weights[t], entropy_weight, grad);
  }
}

void Policy::sample_continuous(const Observation&, Rng&, bool, double*) const {
  FEDRL_CHECK(false && "sample_continuous: not a continuous policy");
}
double Policy::log_prob_continuous(const Observation&, const double*) const {
  FEDRL_CHECK(false && "log_prob_continuous: not a continuous policy");
  return 0.0;
}
void Policy::accumulate_gradient_continuous(const Observation&, const double*, double,
                                            Params&) const {
  FEDRL_CHECK(false && "accumulate_gradient_continuous: not a continuous policy");
}

std::unique_ptr<Policy> TabularSoftmaxPolicy::clone() const {
  return std::make_unique<TabularSoftmaxPolicy>(*this);
}

}  // namespace fedrl
