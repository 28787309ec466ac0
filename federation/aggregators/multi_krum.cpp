// `multi_krum` (SPEC 9): the mean of the q inputs of least Krum score (krum's scores, ties by the
// lowest agent id), summed in agent order; q = defense.q (0: c - f), at most c - f. Needs
// c > 2f + 2. q = 1 is krum.
// Example (krum's, f = 1): scores x0 8, x1 5, x2 10, x3 12, x4 313. q = c - f = 4: the mean of
// x0, x1, x2, x3 = ((0 + 2 + 3 + 0)/4, (0 + 0 + 0 + 2)/4) = (1.25, 0.5); q = 2: x0 and x1,
// R = (1, 0).
#include <algorithm>

#include "federation/aggregators/aggregator.hpp"

namespace fedrl {
namespace {
class MultiKrumAggregator final : public Aggregator {
 public:
  explicit MultiKrumAggregator(const AggregatorConfig& cfg)
      : Aggregator(cfg), q_(static_cast<int>(cfg.params.get_int("defense.q"))) {}
  int min_inputs() const override { return 2 * cfg_.f + 3; }
  void check_inputs(int c, const std::string& where) const override {
    if (q_ > c - cfg_.f)
      cfg_.params.fail("defense.q",
                       "at most c - f = " + std::to_string(c - cfg_.f) + " for " + where,
                       std::to_string(q_));
  }
  Params aggregate(const AggInputs& xs) const override {
    const int c = static_cast<int>(xs.size());
    return mean_of_best(xs, krum_scores(xs, c - cfg_.f - 2), c, static_cast<std::size_t>(-1));
  }
  std::vector<Params> aggregate_without(const AggInputs& xs,
                                        const std::vector<std::size_t>& leave_out) const override {
    const int c = static_cast<int>(xs.size()) - 1;
    const auto scores = krum_scores_without(xs, c - cfg_.f - 2, leave_out);
    std::vector<Params> out;
    for (std::size_t k = 0; k < leave_out.size(); ++k)
      out.push_back(mean_of_best(xs, scores[k], c, leave_out[k]));
    return out;
  }

 private:
  // The mean of the q inputs of least score among the c inputs of xs but `skip`.
  Params mean_of_best(const AggInputs& xs, const std::vector<double>& score, int c,
                      std::size_t skip) const {
    const int q = q_ == 0 ? c - cfg_.f : std::min(q_, c - cfg_.f);
    std::vector<std::size_t> order = by_score(xs, score, skip);
    order.resize(static_cast<std::size_t>(q));
    std::sort(order.begin(), order.end());  // xs is in agent order
    AggInputs chosen;
    for (std::size_t j : order) chosen.push_back(xs[j]);
    return mean_of(chosen);
  }
  int q_;  // defense.q
};
}  // namespace

ParamSpecs multi_krum_params() {
  return {make_spec("defense.q", ParamType::kInt, std::int64_t{0}, "inputs",
                    "multi_krum: the inputs of least score averaged (0: c - f; at most c - f)",
                    0.0)};
}

std::unique_ptr<Aggregator> make_multi_krum_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<MultiKrumAggregator>(cfg);
}

}  // namespace fedrl
