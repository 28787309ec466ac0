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

// How much tabular softmax policies disagree (parameters |S| x |A|, row-major, `actions` per row).
// Over the visited states, those whose row some policy holds changed from `initial` (where every
// policy still holds the initial row they agree trivially: untrained, or trained and then
// aggregated back, e.g. by a median), the mean over states of the mean over pairs of policies of
// the total-variation distance TV(p, q) = 1/2 sum_a |p_a - q_a|, in [0, 1] (0: the policies act
// alike). A constant added to a row changes nothing (softmax ignores it). Empty with fewer than
// 2 policies or no visited state. E.g. initial rows (0, 0); policy A rows (0, 0), (ln 3, 0),
// (1, 1); policy B rows (0, 0), (0, 0), (2, 2): state 0 is unvisited, state 1 gives
// TV((0.75, 0.25), (0.5, 0.5)) = 0.25, state 2 gives 0: disagreement 0.125 over 2 states.
struct PolicyDisagreement {
  double mean_tv = 0;
  int visited_states = 0;
};
std::optional<PolicyDisagreement> policy_disagreement(const std::vector<const Params*>& ps,
                                                      const Params& initial, int actions);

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
