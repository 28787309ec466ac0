// `median` (SPEC 9): R = the coordinate-wise median of the c inputs; even c: the mean of the two
// middle values. Needs c > 2f (an honest majority in every coordinate).
// Example (3 inputs): x0 = (0, 0), x1 = (1, 3), x2 = (10, -2): R = (1, 0).
// Even c: adding x3 = (4, 1): R = ((1 + 4)/2, (0 + 1)/2) = (2.5, 0.5).
#include "agents/aggregator.hpp"
#include "engine/check.hpp"

namespace fedrl {

Params coordinate_median(const AggInputs& xs) {
  FEDRL_CHECK(!xs.empty());
  const Eigen::Index d = xs.front().theta->size();
  Params out(d);
  std::vector<double> col(xs.size());
  for (Eigen::Index i = 0; i < d; ++i) {
    for (std::size_t j = 0; j < xs.size(); ++j) col[j] = (*xs[j].theta)[i];
    out[i] = median_in_place(col);
  }
  return out;
}

namespace {
class MedianAggregator final : public Aggregator {
 public:
  using Aggregator::Aggregator;
  int min_inputs() const override { return 2 * cfg_.f + 1; }
  Params aggregate(const AggInputs& xs) const override { return coordinate_median(xs); }
};
}  // namespace

std::unique_ptr<Aggregator> make_median_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<MedianAggregator>(cfg);
}

}  // namespace fedrl
