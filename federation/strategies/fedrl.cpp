// `fedrl` (paper Alg. 1, SPEC 2): every agent communicates at every episode, every round
// aggregates, nothing is cross-evaluated (a detector on rewards adds cross-evaluations:
// defense.eval_every). An agent communicates at its episodes k with k % interval == 0; intervals
// stay 1 unless a detector's `interval` response raises a flagged agent's (detector.hpp).
// Example: with intervals 1, round k expects all n agents for every k >= 1; an agent at interval 8
// sends at rounds 8, 16, ...
#include "federation/strategies/strategy.hpp"

namespace fedrl {
namespace {
class FedrlStrategy final : public Strategy {
 public:
  using Strategy::Strategy;
  int initial_interval() const override { return 1; }
  bool communicates(int interval, long k) const override { return k % interval == 0; }
  bool aggregates(long) const override { return true; }
  bool cross_evaluates(long, bool) const override { return false; }
  bool mixes_stale(long) const override { return false; }
  std::vector<int> on_evaluations(long, const std::vector<std::vector<double>>&,
                                  const std::vector<bool>&, std::vector<int>&) const override {
    return {};
  }
};
}  // namespace

std::unique_ptr<Strategy> make_fedrl_strategy(const StrategyConfig& cfg) {
  return std::make_unique<FedrlStrategy>(cfg);
}

}  // namespace fedrl
