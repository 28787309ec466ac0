// Metrics over run outputs; pure functions, no simulation state.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace fedrl {

// p_sa = 1 - metric_adv / metric_no_adv (nullopt if the baseline is 0).
std::optional<double> probability_successful_attack(double with_adversary, double baseline);

// Mean of the given parameter vectors.
Eigen::VectorXd mean_params(const std::vector<const Eigen::VectorXd*>& ps);
// Population standard deviation of the elements of v.
double element_std(const Eigen::VectorXd& v);

double mean(const std::vector<double>& v);
double stddev(const std::vector<double>& v);  // sample standard deviation (n - 1); 0 if n < 2

// One metric over the seeds that gave a value: their count, mean, sample standard deviation and
// the half-width of the Student-t 95% confidence interval of the mean,
// ci95 = t_{0.975, n-1} s / sqrt(n) (absent if n < 2). E.g. {1, 2, 3}: mean 2, s 1,
// t_{0.975, 2} = 4.302653, ci95 = 4.302653 / sqrt(3) = 2.484138.
struct SampleStats {
  std::size_t n = 0;
  double mean = 0, std = 0;
  std::optional<double> ci95;
};
SampleStats sample_stats(const std::vector<double>& v);

}  // namespace fedrl
