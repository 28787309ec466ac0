#include "agents/aggregation.hpp"

#include <algorithm>

#include "engine/check.hpp"

namespace fedrl {

SmoothingWeights smoothing_weights(const std::string& schedule, long k, double t, int m,
                                   double alpha_min) {
  FEDRL_CHECK(m >= 1);
  SmoothingWeights w;
  w.m = m;
  if (m == 1) return w;
  FEDRL_CHECK(alpha_min >= 0.0 && alpha_min <= 1.0);
  const double floor = std::max(1.0 / m, alpha_min);
  if (schedule == "constant") {
    w.alpha = floor;
  } else {
    FEDRL_CHECK(schedule == "linear");
    // Past 2 t alpha is at its floor (1 - 2 (1 - floor) <= floor): capping k / t there keeps it
    // finite for a tiny t (k / 1e-310 is inf, and (1 - floor) * inf is NaN when floor = 1).
    const double frac = t > 0 ? std::min(static_cast<double>(k) / t, 2.0) : 1.0;
    w.alpha = std::clamp(1.0 - (1.0 - floor) * frac, floor, 1.0);
  }
  w.beta = (1.0 - w.alpha) / (m - 1);
  return w;
}

std::vector<std::pair<int, Params>> smoothing_average(
    std::vector<std::pair<int, const Params*>> inputs, const SmoothingWeights& w) {
  std::sort(inputs.begin(), inputs.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<int, Params>> out;
  if (inputs.empty()) return out;
  FEDRL_CHECK_EQ(static_cast<int>(inputs.size()), w.m);
  Params sum = Params::Zero(inputs.front().second->size());
  for (const auto& [id, x] : inputs) {
    FEDRL_CHECK_EQ(x->size(), sum.size());
    sum += *x;
  }
  out.reserve(inputs.size());
  for (const auto& [id, x] : inputs) out.emplace_back(id, w.alpha * *x + w.beta * (sum - *x));
  return out;
}

}  // namespace fedrl
