// `fedpg` (SPEC 12; FedPG-BR's "GPOMDP" baseline): single-task federated policy gradient. The
// server holds one policy theta. Each round every agent samples learner.batch episodes with theta
// in its own environment, computes its GPOMDP gradient estimate g_k and sends it (the gradient's
// size on the wire); the server aggregates the round's gradients with defense.aggregator over all
// of them (scope all: the mean is GPOMDP with K agents) and takes one Adam step with learning rate
// fedpg.lr, then replies theta to every agent. Async rounds apply each gradient as it arrives
// (computed at the theta the agent last received: its staleness is counted).
// Example: K = 2 agents, mean: gradients (1, 0) and (3, 2) give R = (2, 1); Adam's first step
// moves theta by fedpg.lr along sign(R): (+lr, +lr).
#include "federation/strategies/strategy.hpp"

namespace fedrl {

ParamSpecs fedpg_params() {
  return {make_spec("fedpg.lr", ParamType::kDouble, 1e-3, "",
                    "fedpg, fedpg_br: the server's Adam learning rate", 0.0, std::nullopt, {},
                    true)};
}

std::unique_ptr<Strategy> make_fedpg_strategy(const StrategyConfig& cfg) {
  return std::make_unique<GradientStrategy>(cfg);  // the default server step: the aggregator
}

}  // namespace fedrl
