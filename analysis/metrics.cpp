#include "analysis/metrics.hpp"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/check.hpp"

namespace fedrl {

std::optional<double> probability_successful_attack(double with_adversary, double baseline) {
  if (baseline <= 0.0) return std::nullopt;
  return 1.0 - with_adversary / baseline;
}

Params mean_params(const std::vector<const Params*>& ps) {
  if (ps.empty()) return Params();
  Params m = Params::Zero(ps.front()->size());
  for (const Params* p : ps) m += *p;
  return m / static_cast<double>(ps.size());
}

double element_std(const Params& v) {
  if (v.size() == 0) return 0.0;
  const double mu = v.mean();
  return std::sqrt((v.array() - mu).square().mean());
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

double mean(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double stddev(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double mu = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - mu) * (x - mu);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

SampleStats sample_stats(const std::vector<double>& v) {
  SampleStats s;
  s.n = v.size();
  s.mean = mean(v);
  s.std = stddev(v);
  if (s.n >= 2) {
    const boost::math::students_t t(static_cast<double>(s.n - 1));
    s.ci95 = boost::math::quantile(t, 0.975) * s.std / std::sqrt(static_cast<double>(s.n));
  }
  return s;
}

}  // namespace fedrl
