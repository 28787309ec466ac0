// The [network] section of the scenario reference.
#include "network/network_spec.hpp"
#include "scenarios/params.hpp"

namespace fedrl {

void declare_network_params(std::vector<ParamSpec>& v) {
  using T = ParamType;
  v.push_back(make_spec("network.model", T::kString, std::string("ideal"), "",
                        "network model: ideal (zero delay)", std::nullopt, std::nullopt,
                        {"ideal"}));
  v.push_back(make_spec("network.header_bytes", T::kInt, std::int64_t{64}, "bytes",
                        "simulated header size of every message", 0.0));
  v.push_back(make_spec("network.bytes_per_value", T::kInt, std::int64_t{4}, "bytes",
                        "simulated size of one parameter on the wire", 1.0, 8.0));
}

NetworkSpec build_network_spec(const ParamSet& p, int) {
  NetworkSpec n;
  n.model = p.get_string("network.model");
  n.header_bytes = static_cast<int>(p.get_int("network.header_bytes"));
  n.bytes_per_value = static_cast<int>(p.get_int("network.bytes_per_value"));
  return n;
}

}  // namespace fedrl
