#include "network/analytic_network.hpp"

#include <algorithm>

#include "engine/check.hpp"
#include "engine/simulation.hpp"
#include "network/network_spec.hpp"

namespace fedrl {

struct AnalyticNetwork::Transfer {
  Message msg;
  Deliver on_delivery;
  Lost on_lost;
  int agent = 0;
  bool up = true;
};

AnalyticNetwork::AnalyticNetwork(const NetworkSpec& spec, int n_agents, std::uint64_t seed)
    : NetworkModel(n_agents),
      outages_(spec.outages),
      availability_(spec.availability),
      reliable_(spec.reliable),
      rto_(from_seconds(spec.retransmit_timeout)) {
  FEDRL_CHECK_EQ(spec.latency.size(), static_cast<std::size_t>(n_agents));
  FEDRL_CHECK_EQ(spec.bandwidth.size(), static_cast<std::size_t>(n_agents));
  FEDRL_CHECK_EQ(spec.jitter.size(), static_cast<std::size_t>(n_agents));
  FEDRL_CHECK_EQ(spec.loss.size(), static_cast<std::size_t>(n_agents));
  FEDRL_CHECK(rto_ > 0);
  for (int i = 0; i < n_agents; ++i)
    for (bool up : {true, false}) {
      Link l;
      l.p = draw_link(spec.latency[i], spec.link_bandwidth(i, up), seed, i, up);
      FEDRL_CHECK(l.p.bandwidth > 0);
      l.jitter = spec.jitter[i];
      l.loss = spec.loss[i];
      l.rng = Rng::stream(seed, static_cast<std::uint64_t>(i), up ? "net.msg.up" : "net.msg.down");
      links_.push_back(std::move(l));
    }
}

void AnalyticNetwork::send(Simulation& sim, Message msg, Deliver on_delivery, Lost on_lost) {
  const bool up = msg.dst == kServerNode;
  const int agent = up ? msg.src : msg.dst;
  FEDRL_CHECK(up != (msg.src == kServerNode));
  FEDRL_CHECK(agent >= 0 && 2 * agent + 1 < static_cast<int>(links_.size()));
  count_sent(msg);
  auto t = std::make_shared<Transfer>();
  t->msg = std::move(msg);
  t->on_delivery = std::move(on_delivery);
  t->on_lost = std::move(on_lost);
  t->agent = agent;
  t->up = up;
  attempt(sim, std::move(t));
}

Time AnalyticNetwork::worst_delivery(int agent, bool up, std::uint64_t wire_bytes) const {
  const Link& l = links_[2 * agent + (up ? 0 : 1)];
  // attempt()'s delay with its jitter draw at its supremum (the sum and the rounding are monotone).
  return from_seconds(l.p.latency + l.jitter + static_cast<double>(wire_bytes) / l.p.bandwidth);
}

void AnalyticNetwork::attempt(Simulation& sim, std::shared_ptr<Transfer> t) {
  Link& l = links_[2 * t->agent + (t->up ? 0 : 1)];
  const double jitter = l.jitter * l.rng.uniform();
  const bool dropped = l.rng.uniform() < l.loss;
  const double seconds =
      l.p.latency + jitter + static_cast<double>(t->msg.wire_bytes) / l.p.bandwidth;
  const Time start = sim.now();
  const Time arrival = add_time(start, from_seconds(seconds));
  auto outage = outage_overlap(outages_, t->agent, t->up, start, arrival);
  if (const auto off = availability_.overlap(t->agent, start, arrival))
    outage = std::max(outage.value_or(*off), *off);  // its agent offline: as an outage
  if (!dropped && !outage) {
    sim.schedule_at(arrival, [this, t] {
      count_delivered(t->msg);
      t->on_delivery(t->msg);
    });
    return;
  }
  if (!reliable_) {
    sim.schedule_at(arrival, [this, t] {
      ++stats_.lost;
      t->on_lost(t->msg);
    });
    return;
  }
  const Time retry = std::max(add_time(start, rto_), outage.value_or(start));
  sim.schedule_at(retry, [this, &sim, t] {
    ++stats_.retransmissions;
    attempt(sim, t);
  });
}

}  // namespace fedrl
