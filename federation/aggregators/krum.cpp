// `krum` (Blanchard et al. 2017, SPEC 9): score(j) = the sum of the squared distances from x_j to
// its c - f - 2 nearest other inputs; R = the input of least score (ties: the lowest agent id).
// Needs c > 2f + 2.
// Example (f = 1, c = 5, 2 neighbours): x0 = (0, 0), x1 = (2, 0), x2 = (3, 0), x3 = (0, 2),
// x4 = (10, 10). Squared distances: 01 4, 02 9, 03 4, 04 200, 12 1, 13 8, 14 164, 23 13, 24 149,
// 34 164. Scores: x0 4 + 4 = 8, x1 1 + 4 = 5, x2 1 + 9 = 10, x3 4 + 8 = 12, x4 149 + 164 = 313.
// R = x1 = (2, 0).
#include <algorithm>
#include <numeric>

#include "engine/check.hpp"
#include "federation/aggregators/aggregator.hpp"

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

std::vector<std::vector<double>> krum_scores_without(const AggInputs& xs, int neighbours,
                                                     const std::vector<std::size_t>& leave_out) {
  const std::size_t m = xs.size(), k_near = static_cast<std::size_t>(neighbours);
  FEDRL_CHECK(neighbours >= 1 && k_near + 1 < m);
  std::vector<double> dist(m * m, 0.0);
  for (std::size_t j = 0; j < m; ++j)
    for (std::size_t k = j + 1; k < m; ++k)
      dist[j * m + k] = dist[k * m + j] = (*xs[j].theta - *xs[k].theta).squaredNorm();
  // Row j: the distances to the others, increasing (ties: lower index); rank[j][k] is k's place,
  // prefix[j][r] the sum of the first r of them (summed in order, as krum_scores sums).
  std::vector<std::vector<std::size_t>> rank(m, std::vector<std::size_t>(m, 0));
  std::vector<std::vector<double>> row(m), prefix(m);
  std::vector<std::size_t> order;
  for (std::size_t j = 0; j < m; ++j) {
    order.clear();
    for (std::size_t k = 0; k < m; ++k)
      if (k != j) order.push_back(k);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      if (value_less(dist[j * m + a], dist[j * m + b])) return true;
      if (value_less(dist[j * m + b], dist[j * m + a])) return false;
      return a < b;
    });
    prefix[j].assign(1, 0.0);
    for (std::size_t r = 0; r < order.size(); ++r) {
      rank[j][order[r]] = r;
      row[j].push_back(dist[j * m + order[r]]);
      if (r <= k_near) prefix[j].push_back(prefix[j].back() + row[j].back());
    }
  }
  std::vector<std::vector<double>> out(leave_out.size(), std::vector<double>(m, 0.0));
  for (std::size_t q = 0; q < leave_out.size(); ++q) {
    const std::size_t t = leave_out[q];
    for (std::size_t j = 0; j < m; ++j) {
      if (j == t) continue;
      const std::size_t r = rank[j][t];
      if (r >= k_near) {
        out[q][j] = prefix[j][k_near];
        continue;
      }
      double sum = prefix[j][r];  // then the next ones after t, in order
      for (std::size_t u = r + 1; u <= k_near; ++u) sum += row[j][u];
      out[q][j] = sum;
    }
  }
  return out;
}

std::vector<std::size_t> by_score(const AggInputs& xs, const std::vector<double>& score,
                                  std::size_t skip) {
  std::vector<std::size_t> order;
  for (std::size_t j = 0; j < xs.size(); ++j)
    if (j != skip) order.push_back(j);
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
  std::vector<Params> aggregate_without(const AggInputs& xs,
                                        const std::vector<std::size_t>& leave_out) const override {
    const int c = static_cast<int>(xs.size()) - 1;
    const auto scores = krum_scores_without(xs, c - cfg_.f - 2, leave_out);
    std::vector<Params> out;
    for (std::size_t q = 0; q < leave_out.size(); ++q)
      out.push_back(*xs[by_score(xs, scores[q], leave_out[q]).front()].theta);
    return out;
  }
};
}  // namespace

std::unique_ptr<Aggregator> make_krum_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<KrumAggregator>(cfg);
}

}  // namespace fedrl
