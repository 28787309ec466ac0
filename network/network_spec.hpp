// What a scenario says about the network, as plain data (built from the [network] keys by
// scenarios/params_network.cpp), and the factory for the model it names.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace fedrl {

class NetworkModel;

struct NetworkSpec {
  std::string model = "ideal";
  int header_bytes = 64;
  int bytes_per_value = 4;
};

std::unique_ptr<NetworkModel> make_network(const NetworkSpec& spec, int n_agents,
                                           std::uint64_t seed);

}  // namespace fedrl
