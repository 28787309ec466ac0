#include "analysis/metrics.hpp"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>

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
  std::vector<Eigen::VectorXd> pi(ps.size(), Eigen::VectorXd(actions));
  double total = 0.0;
  int visited = 0;
  for (Eigen::Index st = 0; st < states; ++st) {
    const Eigen::Index row = st * actions;
    bool changed = false;
    for (const Params* p : ps)
      changed = changed || p->segment(row, actions) != initial.segment(row, actions);
    if (!changed) continue;
    ++visited;
    for (std::size_t a = 0; a < ps.size(); ++a) softmax(ps[a]->data() + row, actions, pi[a].data());
    double tv = 0.0;
    long pairs = 0;
    for (std::size_t a = 0; a < ps.size(); ++a)
      for (std::size_t b = a + 1; b < ps.size(); ++b, ++pairs)
        tv += 0.5 * (pi[a] - pi[b]).cwiseAbs().sum();
    total += tv / static_cast<double>(pairs);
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
