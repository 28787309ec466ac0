// `trimmed_mean` (SPEC 9): per coordinate, drop the f largest and the f smallest of the c values
// and take the mean of the remaining c - 2f (summed in increasing order). Needs c > 2f.
// Example (f = 1, 5 inputs): x0 = (0, 0), x1 = (1, 3), x2 = (10, -2), x3 = (2, 1), x4 = (4, 5).
// Coordinate 0 sorted: 0 1 2 4 10, kept 1 2 4: 7/3. Coordinate 1 sorted: -2 0 1 3 5, kept 0 1 3:
// 4/3. R = (7/3, 4/3).
#include <algorithm>

#include "agents/aggregator.hpp"

namespace fedrl {
namespace {
class TrimmedMeanAggregator final : public Aggregator {
 public:
  using Aggregator::Aggregator;
  int min_inputs() const override { return 2 * cfg_.f + 1; }
  Params aggregate(const AggInputs& xs) const override {
    const std::size_t c = xs.size(), f = static_cast<std::size_t>(cfg_.f);
    const Eigen::Index d = xs.front().theta->size();
    Params out(d);
    std::vector<double> col(c);
    for (Eigen::Index i = 0; i < d; ++i) {
      for (std::size_t j = 0; j < c; ++j) col[j] = (*xs[j].theta)[i];
      std::sort(col.begin(), col.end(), value_less);
      double sum = 0.0;
      for (std::size_t j = f; j < c - f; ++j) sum += col[j];
      out[i] = sum / static_cast<double>(c - 2 * f);
    }
    return out;
  }
};
}  // namespace

std::unique_ptr<Aggregator> make_trimmed_mean_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<TrimmedMeanAggregator>(cfg);
}

}  // namespace fedrl
