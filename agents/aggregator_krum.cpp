// `krum` (Blanchard et al. 2017, SPEC 9): score(j) = the sum of the squared distances from x_j to
// its c - f - 2 nearest other inputs; R = the input of least score (ties: the lowest agent id).
// Needs c > 2f + 2.
// Example (f = 1, c = 5, 2 neighbours): x0 = (0, 0), x1 = (2, 0), x2 = (3, 0), x3 = (0, 2),
// x4 = (10, 10). Squared distances: 01 4, 02 9, 03 4, 04 200, 12 1, 13 8, 14 164, 23 13, 24 149,
// 34 164. Scores: x0 4 + 4 = 8, x1 1 + 4 = 5, x2 1 + 9 = 10, x3 4 + 8 = 12, x4 149 + 164 = 313.
// R = x1 = (2, 0).
#include <algorithm>
#include <numeric>

#include "agents/aggregator.hpp"
#include "engine/check.hpp"

namespace fedrl {

std::vector<double> krum_scores(const AggInputs& xs, int neighbours) {
  const std::size_t c = xs.size();
  FEDRL_CHECK(neighbours >= 1 && static_cast<std::size_t>(neighbours) < c);
  std::vector<double> dist(c * c, 0.0);
  for (std::size_t j = 0; j < c; ++j)
    for (std::size_t k = j + 1; k < c; ++k)
      dist[j * c + k] = dist[k * c + j] = (*xs[j].theta - *xs[k].theta).squaredNorm();
  std::vector<double> score(c), row;
  for (std::size_t j = 0; j < c; ++j) {
    row.clear();
    for (std::size_t k = 0; k < c; ++k)
      if (k != j) row.push_back(dist[j * c + k]);
    std::partial_sort(row.begin(), row.begin() + neighbours, row.end(), value_less);
    score[j] = std::accumulate(row.begin(), row.begin() + neighbours, 0.0);
  }
  return score;
}

std::vector<std::size_t> by_score(const AggInputs& xs, const std::vector<double>& score) {
  std::vector<std::size_t> order(xs.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (value_less(score[a], score[b])) return true;
    if (value_less(score[b], score[a])) return false;
    return xs[a].agent < xs[b].agent;
  });
  return order;
}

namespace {
class KrumAggregator final : public Aggregator {
 public:
  using Aggregator::Aggregator;
  int min_inputs() const override { return 2 * cfg_.f + 3; }
  Params aggregate(const AggInputs& xs) const override {
    const int c = static_cast<int>(xs.size());
    return *xs[by_score(xs, krum_scores(xs, c - cfg_.f - 2)).front()].theta;
  }
};
}  // namespace

std::unique_ptr<Aggregator> make_krum_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<KrumAggregator>(cfg);
}

}  // namespace fedrl
