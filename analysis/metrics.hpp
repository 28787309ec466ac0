// Metrics over run outputs; pure functions, no simulation state.
#pragma once

#include <optional>
#include <vector>

#include "agents/policy.hpp"

namespace fedrl {

// p_sa = 1 - metric_adv / metric_no_adv (nullopt if the baseline is 0).
std::optional<double> probability_successful_attack(double with_adversary, double baseline);

// Mean of the given parameter vectors.
Params mean_params(const std::vector<const Params*>& ps);
// Population standard deviation of the elements of v.
double element_std(const Params& v);

double mean(const std::vector<double>& v);
double stddev(const std::vector<double>& v);  // sample standard deviation (n - 1); 0 if n < 2

}  // namespace fedrl
