#include "network/network_model.hpp"

#include "engine/simulation.hpp"

namespace fedrl {

NetworkModel::NetworkModel(int n_agents) {
  stats_.bytes_sent_by.assign(n_agents, 0);
  stats_.messages_sent_by.assign(n_agents, 0);
  stats_.bytes_received_by.assign(n_agents, 0);
}

void NetworkModel::count_sent(const Message& m) {
  ++stats_.messages;
  stats_.bytes += m.wire_bytes;
  if (m.src >= 0 && m.src < static_cast<int>(stats_.bytes_sent_by.size())) {
    stats_.bytes_sent_by[m.src] += m.wire_bytes;
    ++stats_.messages_sent_by[m.src];
  }
}

void NetworkModel::count_delivered(const Message& m) {
  ++stats_.delivered;
  if (m.dst >= 0 && m.dst < static_cast<int>(stats_.bytes_received_by.size()))
    stats_.bytes_received_by[m.dst] += m.wire_bytes;
}

void IdealNetwork::send(Simulation& sim, Message msg, Deliver on_delivery, Lost) {
  count_sent(msg);
  sim.schedule_in(0, [this, msg = std::move(msg), cb = std::move(on_delivery)]() {
    count_delivered(msg);
    cb(msg);
  });
}

}  // namespace fedrl
