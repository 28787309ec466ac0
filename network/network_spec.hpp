// What a scenario says about the network, as plain data (built from the [network] keys by
// scenarios/params_network.cpp), and the factory for the model it names.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "network/availability.hpp"
#include "network/link_params.hpp"

namespace fedrl {

class NetworkModel;

// Agent i has an uplink (agent -> server) and a downlink (server -> agent). Per-agent values
// below hold one entry per agent after build_network_spec (a single scenario value is repeated;
// a distribution is kept as is and drawn per link by the model from that link's stream).
struct NetworkSpec {
  std::string model = "ideal";  // ideal | analytic | simgrid
  int header_bytes = 64;
  int bytes_per_value = 4;

  // analytic and simgrid: per-agent access links (same parameters for up and down).
  std::vector<Dist> latency;         // s, one per agent (drawn once per link)
  std::vector<Dist> bandwidth;       // bytes/s, one per agent (drawn once per link)
  std::vector<Dist> bandwidth_down;  // downlinks' bytes/s if not those of `bandwidth` (empty)
  std::vector<double> jitter;        // s, per message extra delay uniform in [0, jitter)
  std::vector<double> loss;          // probability that one transmission attempt is lost
  bool reliable = true;              // reliable: retransmit after a timeout; lossy: on_lost
  double retransmit_timeout = 0.2;   // s, from an attempt's start to its resend
  std::vector<Outage> outages;
  Availability availability;  // agents' offline windows (analytic only)

  // simgrid only.
  double server_bandwidth = 1.25e9;    // bytes/s of the shared server link (generated star)
  double server_latency = 0.0;         // s of the shared server link
  std::string platform;                // SimGrid platform XML ("" = generate the star)
  std::vector<std::string> hosts;      // agent i's host name in the platform file (one per agent)
  std::string server_host = "server";  // the server's host name in the platform file
  bool simgrid_log = false;            // let SimGrid print its own log (warnings and above)
  // Not a scenario key: at most this many maestro comms in flight, beyond which transfers go
  // through actors (network/README.md); the tests set 0 to run every comm through actors.
  int simgrid_direct_comms = 1000;

  // Agent i's uplink (up) or downlink bandwidth.
  const Dist& link_bandwidth(int i, bool up) const {
    return up || bandwidth_down.empty() ? bandwidth[i] : bandwidth_down[i];
  }
};

// Throws InputError for a second simgrid network in one process (see network/README.md).
std::unique_ptr<NetworkModel> make_network(const NetworkSpec& spec, int n_agents,
                                           std::uint64_t seed);

}  // namespace fedrl
