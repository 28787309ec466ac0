#include "engine/check.hpp"
#include "network/analytic_network.hpp"
#include "network/network_model.hpp"
#include "network/network_spec.hpp"
#include "network/simgrid_module.hpp"

namespace fedrl {

std::unique_ptr<NetworkModel> make_network(const NetworkSpec& spec, int n_agents,
                                           std::uint64_t seed) {
  if (spec.model == "analytic") return std::make_unique<AnalyticNetwork>(spec, n_agents, seed);
  if (spec.model == "simgrid") return make_simgrid_network(spec, n_agents, seed);
  FEDRL_CHECK(spec.model == "ideal");
  return std::make_unique<IdealNetwork>(n_agents);
}

}  // namespace fedrl
