#include "federation/strategies/strategy.hpp"

#include "federation/aggregators/aggregator.hpp"

namespace fedrl {

std::unique_ptr<Strategy> make_fedrl_strategy(const StrategyConfig& cfg);
std::unique_ptr<Strategy> make_coma_strategy(const StrategyConfig& cfg);
std::unique_ptr<Strategy> make_fedpg_strategy(const StrategyConfig& cfg);
std::unique_ptr<Strategy> make_fedpg_br_strategy(const StrategyConfig& cfg);
ParamSpecs fedpg_params();
ParamSpecs fedpg_br_params();

const std::vector<StrategyEntry>& strategy_registry() {
  static const std::vector<StrategyEntry> table = {
      {"fedrl", make_fedrl_strategy, "paper Alg. 1: every agent communicates every episode"},
      {"coma", make_coma_strategy,
       "ComA-FedRL, Alg. 2-3: pre-train with cross-evaluation, then per-agent intervals"},
      {"fedpg", make_fedpg_strategy,
       "federated policy gradient (SPEC 12): one server policy; agents send GPOMDP gradients over "
       "learner.batch episodes; the server aggregates them (defense.aggregator, scope all) and "
       "takes one Adam step (fedpg.lr)",
       fedpg_params},
      {"fedpg_br", make_fedpg_br_strategy,
       "FedPG-BR (Fan et al. 2021, SPEC 12): random batch sizes, the two-threshold Byzantine "
       "filter, the server's SCSG inner loop with importance weights (keys fedpg_br.*)",
       fedpg_br_params},
  };
  return table;
}

const ParamSet& strategy_defaults() {
  static const ParamSet defaults = defaults_of(registered_params(strategy_registry()));
  return defaults;
}

ServerStep Strategy::step(ServerPolicy& server, const AggInputs& gradients, long) const {
  ServerStep out;
  const AggInputs xs = sorted_by_agent(gradients);
  if (xs.empty()) return out;
  // R over all inputs (scope all): the rule's aggregate of the m gradients; of one gradient (an
  // async answer), that gradient, for every rule. Fewer inputs than the rule needs: no step.
  if (xs.size() > 1 && static_cast<int>(xs.size()) < server.aggregator->min_inputs()) return out;
  server.optimizer.apply(server.policy->params(),
                         xs.size() == 1 ? *xs.front().theta : server.aggregator->aggregate(xs));
  ++server.version;
  out.stepped = true;
  return out;
}

std::unique_ptr<Strategy> make_strategy(const StrategyConfig& cfg) {
  return make_registered(strategy_registry(), cfg.name, cfg);
}

std::vector<std::string> strategy_names() { return registered_names(strategy_registry()); }

}  // namespace fedrl
