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

Eigen::VectorXd mean_params(const std::vector<const Eigen::VectorXd*>& ps) {
  if (ps.empty()) return Eigen::VectorXd();
  Eigen::VectorXd m = Eigen::VectorXd::Zero(ps.front()->size());
  for (const Eigen::VectorXd* p : ps) m += *p;
  return m / static_cast<double>(ps.size());
}

double element_std(const Eigen::VectorXd& v) {
  if (v.size() == 0) return 0.0;
  const double mu = v.mean();
  return std::sqrt((v.array() - mu).square().mean());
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
