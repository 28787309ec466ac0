// `norm_clipping` (SPEC 9): every input scaled to at most M = the median of the input norms
// (x_j min(1, M / ||x_j||)), then their mean (agent order). Needs c > 2f.
// Example: x0 = (3, 4) (norm 5), x1 = (0, 1) (norm 1), x2 = (6, 8) (norm 10): M = 5, x2 becomes
// (3, 4); R = ((3 + 0 + 3)/3, (4 + 1 + 4)/3) = (2, 3).
#include <algorithm>

#include "federation/aggregators/aggregator.hpp"

namespace fedrl {
namespace {
class NormClippingAggregator final : public Aggregator {
 public:
  using Aggregator::Aggregator;
  int min_inputs() const override { return 2 * cfg_.f + 1; }
  Params aggregate(const AggInputs& xs) const override {
    std::vector<double> norms;
    for (const AggInput& x : xs) norms.push_back(x.theta->norm());
    const double bound = median_in_place(norms);
    Params sum = Params::Zero(xs.front().theta->size());
    for (const AggInput& x : xs) {
      const double norm = x.theta->norm();
      if (norm > bound)
        sum += (bound / norm) * *x.theta;
      else
        sum += *x.theta;
    }
    return sum / static_cast<double>(xs.size());
  }
};
}  // namespace

std::unique_ptr<Aggregator> make_norm_clipping_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<NormClippingAggregator>(cfg);
}

}  // namespace fedrl
