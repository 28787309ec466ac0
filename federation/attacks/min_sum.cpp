// `min_sum` (Shejwalkar and Houmansadr 2021, SPEC 10): theta_l^- = mu_t + gamma p,
// p = -sigma_t / ||sigma_t||, gamma the largest value (largest_gamma: 30 halvings from 10) with
//   sum_j ||theta_l^- - theta_j||^2 <= max_k sum_j ||theta_k - theta_j||^2   (j, k honest),
// so its squared distances to the honest updates sum to no more than an honest update's. Needs
// omniscient knowledge; with no honest update in the round it sends the initial parameters.
// Example: honest (0, 0), (2, 0), (0, 2): the honest sums are 4 + 4 = 8 for (0, 0) and 4 + 8 = 12
// for (2, 0) and (0, 2): the bound is 12. For x = mu_t + gamma p (||p|| = 1),
// sum_j ||x - theta_j||^2 = 3 ||x - mu_t||^2 + sum_j ||theta_j - mu_t||^2 = 3 gamma^2 + 16/3,
// so 3 gamma^2 + 16/3 = 12 gives gamma = sqrt(20/9) = 1.4907.
#include <algorithm>

#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
// The sum of the squared distances from x to the honest updates.
double sum_of_squares(const Params& x, const HonestView& h) {
  double s = 0.0;
  for (const Params* a : h.updates) s += (x - *a).squaredNorm();
  return s;
}
}  // namespace

std::unique_ptr<Attack> make_min_sum_attack(const AttackConfig& cfg) {
  return make_perturbed_mean_attack(cfg, sum_of_squares);
}

}  // namespace fedrl
