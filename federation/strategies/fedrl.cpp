// `fedrl` (paper Alg. 1, SPEC 2): every agent communicates at every episode, every round
// aggregates, nothing is cross-evaluated (a detector on rewards adds cross-evaluations:
// defense.eval_every). An agent communicates at its episodes k with k % interval == 0; intervals
// stay 1 unless a detector's `interval` response raises a flagged agent's (detector.hpp).
// Example: with intervals 1, round k expects all n agents for every k >= 1; an agent at interval 8
// sends at rounds 8, 16, ...
#include "federation/strategies/strategy.hpp"

namespace fedrl {

std::unique_ptr<Strategy> make_fedrl_strategy(const StrategyConfig& cfg) {
  return std::make_unique<EveryRoundStrategy>(cfg);
}

}  // namespace fedrl
