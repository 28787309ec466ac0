// `median` (SPEC 9): R = the coordinate-wise median of the c inputs; even c: the mean of the two
// middle values. Needs c > 2f (an honest majority in every coordinate).
// Example (3 inputs): x0 = (0, 0), x1 = (1, 3), x2 = (10, -2): R = (1, 0).
// Even c: adding x3 = (4, 1): R = ((1 + 4)/2, (0 + 1)/2) = (2.5, 0.5).
#include <algorithm>
#include <numeric>

#include "engine/check.hpp"
#include "federation/aggregators/aggregator.hpp"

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

std::vector<Params> coordinate_median_without(const AggInputs& xs,
                                              const std::vector<std::size_t>& leave_out) {
  const std::size_t m = xs.size();
  FEDRL_CHECK(m >= 2);
  const Eigen::Index d = xs.front().theta->size();
  std::vector<Params> out(leave_out.size(), Params(d));
  std::vector<double> sorted(m);
  std::vector<std::size_t> order(m), rank(m);
  const std::size_t c = m - 1;  // values left after one is removed
  for (Eigen::Index i = 0; i < d; ++i) {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const double va = (*xs[a].theta)[i], vb = (*xs[b].theta)[i];
      if (value_less(va, vb)) return true;
      if (value_less(vb, va)) return false;
      return a < b;
    });
    for (std::size_t j = 0; j < m; ++j) {
      sorted[j] = (*xs[order[j]].theta)[i];
      rank[order[j]] = j;
    }
    for (std::size_t k = 0; k < leave_out.size(); ++k) {
      const std::size_t r = rank[leave_out[k]];
      // The j-th smallest value once rank r is removed.
      auto at = [&](std::size_t j) { return sorted[j < r ? j : j + 1]; };
      out[k][i] = c % 2 == 1 ? at(c / 2) : (at(c / 2 - 1) + at(c / 2)) / 2;
    }
  }
  return out;
}

namespace {
class MedianAggregator final : public Aggregator {
 public:
  using Aggregator::Aggregator;
  int min_inputs() const override { return 2 * cfg_.f + 1; }
  Params aggregate(const AggInputs& xs) const override { return coordinate_median(xs); }
  std::vector<Params> aggregate_without(const AggInputs& xs,
                                        const std::vector<std::size_t>& leave_out) const override {
    return coordinate_median_without(xs, leave_out);
  }
};
}  // namespace

std::unique_ptr<Aggregator> make_median_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<MedianAggregator>(cfg);
}

}  // namespace fedrl
