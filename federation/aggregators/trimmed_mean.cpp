// `trimmed_mean` (SPEC 9): per coordinate, drop the f largest and the f smallest of the c values
// and take the mean of the remaining c - 2f (summed in increasing order). Needs c > 2f.
// Example (f = 1, 5 inputs): x0 = (0, 0), x1 = (1, 3), x2 = (10, -2), x3 = (2, 1), x4 = (4, 5).
// Coordinate 0 sorted: 0 1 2 4 10, kept 1 2 4: 7/3. Coordinate 1 sorted: -2 0 1 3 5, kept 0 1 3:
// 4/3. R = (7/3, 4/3).
#include <algorithm>

#include "federation/aggregators/aggregator.hpp"

namespace fedrl {
namespace {
class TrimmedMeanAggregator final : public Aggregator {
 public:
  using Aggregator::Aggregator;
  int min_inputs() const override { return 2 * cfg_.f + 1; }
  Params aggregate(const AggInputs& xs) const override {
    return trimmed(xs, {static_cast<std::size_t>(-1)}).front();
  }
  std::vector<Params> aggregate_without(const AggInputs& xs,
                                        const std::vector<std::size_t>& leave_out) const override {
    return trimmed(xs, leave_out);
  }

 private:
  // The trimmed mean of xs without xs[t] for each t (none: t out of range), from one sort of
  // each coordinate; the kept values are summed in increasing order.
  std::vector<Params> trimmed(const AggInputs& xs,
                              const std::vector<std::size_t>& leave_out) const {
    const std::size_t m = xs.size(), f = static_cast<std::size_t>(cfg_.f);
    const Eigen::Index d = xs.front().theta->size();
    std::vector<Params> out(leave_out.size(), Params(d));
    std::vector<std::pair<double, std::size_t>> col(m);
    for (Eigen::Index i = 0; i < d; ++i) {
      for (std::size_t j = 0; j < m; ++j) col[j] = {(*xs[j].theta)[i], j};
      std::sort(col.begin(), col.end(), [](const auto& a, const auto& b) {
        if (value_less(a.first, b.first)) return true;
        if (value_less(b.first, a.first)) return false;
        return a.second < b.second;
      });
      for (std::size_t k = 0; k < leave_out.size(); ++k) {
        const std::size_t c = leave_out[k] < m ? m - 1 : m;
        double sum = 0.0;
        for (std::size_t j = 0, kept = 0; j < m; ++j) {
          if (col[j].second == leave_out[k]) continue;
          if (kept >= f && kept < c - f) sum += col[j].first;
          ++kept;
        }
        out[k][i] = sum / static_cast<double>(c - 2 * f);
      }
    }
    return out;
  }
};
}  // namespace

std::unique_ptr<Aggregator> make_trimmed_mean_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<TrimmedMeanAggregator>(cfg);
}

}  // namespace fedrl
