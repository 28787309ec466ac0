// `fedrl` (paper Alg. 1, SPEC 2): every agent communicates at every episode, every round
// aggregates, nothing is cross-evaluated.
// Example: intervals stay 1; round k expects all n agents for every k >= 1.
#include "agents/strategy.hpp"

namespace fedrl {
namespace {
class FedrlStrategy final : public Strategy {
 public:
  using Strategy::Strategy;
  int initial_interval() const override { return 1; }
  bool communicates(int, long) const override { return true; }
  bool aggregates(long) const override { return true; }
  bool cross_evaluates(long, bool) const override { return false; }
  bool mixes_stale(long) const override { return false; }
  void on_evaluations(long, const std::vector<std::vector<double>>&,
                      std::vector<int>&) const override {}
};
}  // namespace

std::unique_ptr<Strategy> make_fedrl_strategy(const StrategyConfig& cfg) {
  return std::make_unique<FedrlStrategy>(cfg);
}

}  // namespace fedrl
