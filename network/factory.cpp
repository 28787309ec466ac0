#include "engine/check.hpp"
#include "network/network_model.hpp"
#include "network/network_spec.hpp"

namespace fedrl {

std::unique_ptr<NetworkModel> make_network(const NetworkSpec& spec, int n_agents, std::uint64_t) {
  FEDRL_CHECK(spec.model == "ideal");
  return std::make_unique<IdealNetwork>(n_agents);
}

}  // namespace fedrl
