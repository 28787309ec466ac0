// `mean` (the paper, SPEC 2 and 9): R = the mean of the inputs.
// Scope others: theta_i^+ = alpha x_i + beta sum_{j != i} x_j, beta = (1 - alpha)/(m - 1), which
// is alpha x_i + (1 - alpha) mean_{j != i} x_j. Computed as the paper runs have always computed it
// (the fingerprints pin these bits): a round's replies as alpha x_i + beta (S - x_i), S the sum of
// all inputs in agent order (smoothing_average), an async reply as alpha x_i + beta (the sum of
// the others in agent order, from zero).
// Scope all: theta_i^+ = alpha x_i + (1 - alpha) (S / m).
// Example (alpha = 0.5, m = 3, beta = 0.25): x0 = (0, 0), x1 = (3, 6), x2 = (6, 0):
// scope others: theta_0^+ = 0.25 (9, 6) = (2.25, 1.5), theta_1^+ = (1.5, 3) + 0.25 (6, 0) =
// (3, 3), theta_2^+ = (3, 0) + 0.25 (3, 6) = (3.75, 1.5); scope all: R = (3, 2),
// theta_0^+ = (1.5, 1).
#include <algorithm>

#include "engine/check.hpp"
#include "federation/aggregators/aggregator.hpp"

namespace fedrl {
namespace {
class MeanAggregator final : public Aggregator {
 public:
  using Aggregator::Aggregator;
  Params aggregate(const AggInputs& xs) const override { return mean_of(xs); }

  std::vector<Reply> replies(AggInputs inputs, const SmoothingWeights& w,
                             const std::vector<int>& targets) const override {
    if (scope_all()) return Aggregator::replies(std::move(inputs), w, targets);
    std::vector<std::pair<int, const Params*>> in;
    for (const AggInput& x : inputs) in.emplace_back(x.agent, x.theta);
    std::vector<std::pair<int, Params>> all = smoothing_average(std::move(in), w, pool_);
    std::vector<Reply> out;
    for (int id : targets) {  // `all` is in agent order
      auto it = std::lower_bound(all.begin(), all.end(), id,
                                 [](const auto& p, int v) { return p.first < v; });
      FEDRL_CHECK(it != all.end() && it->first == id);
      out.push_back(Reply{id, std::move(it->second), w, false});
    }
    return out;
  }

  Reply reply(AggInputs inputs, const SmoothingWeights& w, int target) const override {
    if (scope_all()) return Aggregator::reply(std::move(inputs), w, target);
    inputs = sorted_by_agent(std::move(inputs));
    FEDRL_CHECK_EQ(w.m, static_cast<int>(inputs.size()));
    const Params* own = nullptr;
    for (const AggInput& x : inputs)
      if (x.agent == target) own = x.theta;
    FEDRL_CHECK(own != nullptr);
    Params others = Params::Zero(own->size());
    for (const AggInput& x : inputs)
      if (x.agent != target) others += *x.theta;
    return Reply{target, w.alpha * *own + w.beta * others, w, false};
  }
};
}  // namespace

std::unique_ptr<Aggregator> make_mean_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<MeanAggregator>(cfg);
}

}  // namespace fedrl
