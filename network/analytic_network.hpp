// The analytic network: every agent has an uplink and a downlink to the server, each with its own
// latency, bandwidth, jitter, loss probability and outage windows. No sharing and no queueing:
// every transfer gets its link's full bandwidth, however many are in flight (contention is what
// the simgrid model adds). One attempt of a message of B wire bytes started at t takes
//   d = latency + jitter * U + B / bandwidth   (U uniform in [0, 1) from the link's stream)
// and fails if its loss draw hits or an outage window of its link overlaps [t, t + d]. A failed
// attempt is, under the reliable transport, resent at max(t + retransmit_timeout, end of the
// overlapping outage) and counted in stats().retransmissions (delivery is late but certain);
// under the lossy transport on_lost is called at t + d. Draws: per link, per attempt, jitter
// then loss, from the stream (seed, agent, "net.msg.up" | "net.msg.down"). An offline window of
// the agent (spec.availability) is an outage of both of its links.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/rng.hpp"
#include "network/availability.hpp"
#include "network/link_params.hpp"
#include "network/network_model.hpp"

namespace fedrl {

struct NetworkSpec;

class AnalyticNetwork final : public NetworkModel {
 public:
  // spec's per-agent vectors hold n_agents entries (build_network_spec guarantees it).
  AnalyticNetwork(const NetworkSpec& spec, int n_agents, std::uint64_t seed);
  std::string name() const override { return "analytic"; }
  // One end must be the server (kServerNode), the other an agent in [0, n_agents).
  void send(Simulation& sim, Message msg, Deliver on_delivery, Lost on_lost) override;
  // Exact: the link's latency + its jitter + wire_bytes / its bandwidth (no sharing).
  Time worst_delivery(int agent, bool up, std::uint64_t wire_bytes) const override;

  // The drawn parameters of agent i's uplink (up) or downlink.
  const LinkDraw& link(int agent, bool up) const { return links_[2 * agent + (up ? 0 : 1)].p; }

 private:
  struct Link {
    LinkDraw p;
    double jitter = 0.0;  // s
    double loss = 0.0;    // probability per attempt
    Rng rng;              // per-message draws
  };
  struct Transfer;
  void attempt(Simulation& sim, std::shared_ptr<Transfer> t);

  std::vector<Link> links_;  // 2 * agent (uplink), 2 * agent + 1 (downlink)
  std::vector<Outage> outages_;
  Availability availability_;
  bool reliable_ = true;
  Time rto_ = 0;
};

}  // namespace fedrl
