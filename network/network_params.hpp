// The [network] keys (network_params.cpp) and the typed network spec built from them: link
// values and their distributions (network/link_params.hpp), outage windows, the transport, the
// simgrid platform. Every value a draw can take is checked before a run.
#pragma once

#include <cstdint>

#include "engine/params.hpp"
#include "network/network_spec.hpp"

namespace fedrl {

ParamSpecs network_params();
// Builds the [network] part of a scenario; throws InputError naming the key.
NetworkSpec build_network_spec(const ParamSet& params, int n_agents);
// Throws InputError unless a message of `max_bytes` crosses every link of `n` (its slowest draw:
// the largest latency and jitter, the smallest bandwidth) within the clock's range.
void check_transfer_times(const ParamSet& params, const NetworkSpec& n, std::uint64_t max_bytes);

}  // namespace fedrl
