#include "federation/strategies/strategy.hpp"

namespace fedrl {

std::unique_ptr<Strategy> make_fedrl_strategy(const StrategyConfig& cfg);
std::unique_ptr<Strategy> make_coma_strategy(const StrategyConfig& cfg);

const std::vector<StrategyEntry>& strategy_registry() {
  static const std::vector<StrategyEntry> table = {
      {"fedrl", make_fedrl_strategy, "paper Alg. 1: every agent communicates every episode"},
      {"coma", make_coma_strategy,
       "ComA-FedRL, Alg. 2-3: pre-train with cross-evaluation, then per-agent intervals"},
  };
  return table;
}

std::unique_ptr<Strategy> make_strategy(const StrategyConfig& cfg) {
  return make_registered(strategy_registry(), cfg.name, cfg);
}

std::vector<std::string> strategy_names() { return registered_names(strategy_registry()); }

}  // namespace fedrl
