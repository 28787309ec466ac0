// The network interface: send a message of N simulated bytes from node A to node B; the model
// schedules its delivery on the Simulation (or reports it lost). Node 0..n-1 are agents, node
// kServerNode is the server. Only network/simgrid*.cpp include SimGrid headers.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/time.hpp"

namespace fedrl {

class Simulation;

inline constexpr int kServerNode = -1;

struct Message {
  int src = 0;
  int dst = 0;
  std::uint64_t wire_bytes = 0;  // simulated size on the wire, independent of the payload
  int kind = 0;                  // the sender's tag (update, reply, interval, ...)
  std::int64_t round = 0;
  std::shared_ptr<const void> payload;  // in-memory content, owned by the sender (may be null)
};

struct NetworkStats {
  std::uint64_t messages = 0;  // messages handed to send()
  std::uint64_t bytes = 0;     // wire bytes handed to send()
  std::uint64_t delivered = 0;
  std::uint64_t lost = 0;                    // given up (lossy transport or outage without retry)
  std::uint64_t retransmissions = 0;         // resends by the reliable transport
  std::vector<std::uint64_t> bytes_sent_by;  // per agent (server excluded)
  std::vector<std::uint64_t> messages_sent_by;   // per agent
  std::vector<std::uint64_t> bytes_received_by;  // per agent
};

class NetworkModel {
 public:
  using Deliver = std::function<void(const Message&)>;
  // Called when a message is given up for good (loss without retransmission, outage).
  using Lost = std::function<void(const Message&)>;

  virtual ~NetworkModel() = default;
  virtual std::string name() const = 0;
  // Starts the transfer at sim.now(). Exactly one of on_delivery / on_lost is called later
  // (never synchronously inside send()).
  virtual void send(Simulation& sim, Message msg, Deliver on_delivery, Lost on_lost) = 0;
  // The longest a delivered attempt of a message of `wire_bytes` between agent `agent` and the
  // server can take (up: towards the server), loss, retransmission and outages aside: what a
  // timeout that must not cut off a message in flight waits for (federation.barrier_timeout's
  // default under the lossy transport). Each model states the bound it gives.
  virtual Time worst_delivery(int agent, bool up, std::uint64_t wire_bytes) const = 0;
  const NetworkStats& stats() const { return stats_; }

 protected:
  explicit NetworkModel(int n_agents);
  void count_sent(const Message& m);
  void count_delivered(const Message& m);
  NetworkStats stats_;
};

// Zero delay: delivery is an event at the send time (after the events already queued then).
class IdealNetwork final : public NetworkModel {
 public:
  explicit IdealNetwork(int n_agents) : NetworkModel(n_agents) {}
  std::string name() const override { return "ideal"; }
  void send(Simulation& sim, Message msg, Deliver on_delivery, Lost on_lost) override;
  Time worst_delivery(int, bool, std::uint64_t) const override { return 0; }
};

}  // namespace fedrl
