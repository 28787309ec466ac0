// The simgrid network: SimGrid 3.32's flow-level model (CM02 with crosstraffic off and all
// factors 1, so k simultaneous transfers of B bytes through a link of bandwidth W that only they
// cross take latency + k * B / W) co-simulated with the DES kernel. send() starts a comm at
// sim.now(): a mailbox transfer between two pooled actors, one on each end's host, woken at that
// date; advance_until() runs SimGrid's engine to the next event time, stopping early at each
// completion, and turns completed comms into delivery events at their completion time (rounded to
// ns, never before sim.now()). SimGrid does the bandwidth sharing. Built as the module
// libfedrl_simgrid.so (network/simgrid_module.hpp), the only code linked with SimGrid.
//
// Platform: either generated (a star: host "server" behind one shared link "server-link" that
// every transfer crosses in both directions, and per agent i a host "agent-i" with an uplink
// "agent-i-up" and a downlink "agent-i-down", drawn like the analytic model's links), or read
// from a SimGrid platform XML file with spec.hosts naming each agent's host and spec.server_host
// the server's. Outage windows switch the generated links off through SimGrid state profiles
// (an agent outage: both its links; a server outage: the server link); comms crossing a link that
// is off fail. Loss is drawn per attempt from the link's stream (the comm still occupies the
// network). A failed or lost attempt is resent (reliable; counted in retransmissions) at
// max(start + retransmit_timeout, end of the outage window, failure time), or reported lost.
//
// SimGrid's engine is a process-wide singleton that cannot be re-created, and its platform is
// sealed at the first run: a process can hold ONE simgrid network in its whole life. A second
// construction (in any thread) throws InputError; fedrl runs each simgrid run of a sweep, and a
// simgrid run's honest twin, in a worker process (scenarios/worker.hpp).
#pragma once

#include <cstdint>
#include <memory>

#include "engine/simulation.hpp"
#include "network/network_model.hpp"

namespace fedrl {

struct NetworkSpec;

class SimgridNetwork final : public NetworkModel, public CoSimulator {
 public:
  // Throws InputError if the process already used SimGrid, or the platform file or a host name
  // is invalid. Registers with the Simulation at the first send(); that Simulation must not be
  // run after this network is destroyed.
  SimgridNetwork(const NetworkSpec& spec, int n_agents, std::uint64_t seed);
  ~SimgridNetwork() override;
  std::string name() const override { return "simgrid"; }
  // One end must be the server, the other an agent. All sends use the same Simulation.
  void send(Simulation& sim, Message msg, Deliver on_delivery, Lost on_lost) override;
  // The route's latency + F * wire_bytes / the bandwidth of its narrowest link, F = 4 n_agents:
  // a bound while no link carries more than four transfers per agent at once (each agent's update
  // and evaluation report up, the server's reply and request down) and the platform holds no
  // bandwidth or latency profile.
  Time worst_delivery(int agent, bool up, std::uint64_t wire_bytes) const override;

  void advance_until(Simulation& sim, Time limit) override;
  bool busy() const override;

  // True once some SimgridNetwork was constructed in this process.
  static bool engine_used();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fedrl
