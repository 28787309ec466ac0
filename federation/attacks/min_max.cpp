// `min_max` (Shejwalkar and Houmansadr 2021, SPEC 10): theta_l^- = mu_t + gamma p,
// p = -sigma_t / ||sigma_t||, gamma the largest value (largest_gamma: 30 halvings from 10) with
//   max_j ||theta_l^- - theta_j|| <= max_{j,k} ||theta_j - theta_k||   (j, k honest),
// so the adversary is no farther from any honest update than two honest updates are from each
// other. Needs omniscient knowledge; with no honest update in the round it sends the initial
// parameters.
// Example: honest (0, 0), (2, 0), (0, 2): mu_t = (2/3, 2/3), sigma_t = (2/sqrt 3, 2/sqrt 3),
// p = -(1, 1)/sqrt 2; the honest spread is sqrt 8. With a = gamma/sqrt 2 the farthest honest
// update from mu_t + gamma p is (2, 0) (and (0, 2)): (4/3 + a)^2 + (2/3 - a)^2 = 8, i.e.
// 9a^2 + 6a - 26 = 0, a = (sqrt 972 - 6)/18 = 1.39872, gamma = 1.97809.
#include <algorithm>

#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
// The farthest honest update from x; for an honest update, the honest spread max_k ||x_j - x_k||.
double farthest(const Params& x, const HonestView& h) {
  double far = 0.0;
  for (const Params* a : h.updates) far = std::max(far, (x - *a).norm());
  return far;
}
}  // namespace

std::unique_ptr<Attack> make_min_max_attack(const AttackConfig& cfg) {
  return make_perturbed_mean_attack(cfg, farthest);
}

}  // namespace fedrl
