#include <limits>

#include "network/simgrid_network_impl.hpp"

namespace fedrl {

bool SimgridNetwork::engine_used() { return g_engine_claimed.load(); }

SimgridNetwork::SimgridNetwork(const NetworkSpec& spec, int n_agents, std::uint64_t seed)
    : NetworkModel(n_agents), impl_(std::make_unique<Impl>(*this)) {
  if (g_engine_claimed.exchange(true))
    throw InputError(
        "network.model: expected one simgrid simulation per process (SimGrid's engine is a "
        "process-wide singleton), found a second one; run simgrid scenarios in separate "
        "processes");
  Impl& m = *impl_;
  m.outages = spec.outages;
  m.reliable = spec.reliable;
  m.rto = from_seconds(spec.retransmit_timeout);
  m.generated = spec.platform.empty();
  m.direct_max = static_cast<std::size_t>(std::max(0, spec.simgrid_direct_comms));
  FEDRL_CHECK(m.rto > 0);
  FEDRL_CHECK_EQ(spec.loss.size(), static_cast<std::size_t>(n_agents));
  m.loss = spec.loss;
  for (int i = 0; i < n_agents; ++i)
    for (bool up : {true, false})
      m.msg_rng.push_back(
          Rng::stream(seed, static_cast<std::uint64_t>(i), up ? "net.msg.up" : "net.msg.down"));

  xbt_log_control_set(spec.simgrid_log ? "root.thresh:warning" : "root.thresh:critical");
  m.engine = new sg4::Engine("fedrl");  // never deleted: SimGrid cannot re-create it
  // The fixed settings (kFixedConfig): exact fair sharing, small stacks for the transfer actors
  // (one per end of each concurrent transfer: 2 * 10,000 for 10,000 agents; see dispatch).
  mallopt(M_MMAP_THRESHOLD, kHeapMapThreshold);
  for (const auto& [k, v] : kFixedConfig) sg4::Engine::set_config(std::string(k) + ":" + v);
  sg4::Activity::set_vetoed_activities(&g_stop_marks);
  sg4::Link::on_communication_state_change_cb([](const simgrid::kernel::resource::NetworkAction& a,
                                                 simgrid::kernel::resource::Action::State) {
    // SimGrid 3.32 installs only a forward declaration of NetworkAction, whose one base is
    // Action (src/kernel/resource/NetworkModel.hpp): read it through that base.
    if (g_on_action_end)
      g_on_action_end(reinterpret_cast<const simgrid::kernel::resource::Action&>(a));
  });
  if (m.generated)
    m.build_star(spec, n_agents, seed);
  else
    m.load_file(spec, n_agents);
  m.idle.resize(static_cast<std::size_t>(n_agents) + 1);
  for (int i = 0; i < n_agents; ++i)
    for (const char* dir : {"up-", "down-"})
      m.mailbox.push_back(sg4::Mailbox::by_name(std::string(dir) + std::to_string(i)));
  g_on_action_end = [impl = impl_.get()](const simgrid::kernel::resource::Action& a) {
    impl->on_action_end(a);
  };
}

SimgridNetwork::~SimgridNetwork() {
  // Like any model, it must not be destroyed while its Simulation is still run (its events hold
  // it); the Simulation may already be gone, so it is not touched here.
  g_on_action_end = nullptr;
  // The pool actors stay suspended for ever (the engine is never run again); the state their code
  // refers to is kept, never freed.
  static auto* kept = new std::vector<std::unique_ptr<Impl::Worker>>();
  for (auto& w : impl_->workers) kept->push_back(std::move(w));
}

void SimgridNetwork::send(Simulation& sim, Message msg, Deliver on_delivery, Lost on_lost) {
  Impl& m = *impl_;
  if (m.sim == nullptr) {
    m.sim = &sim;
    sim.set_co_simulator(this);
  }
  FEDRL_CHECK(m.sim == &sim);
  const bool up = msg.dst == kServerNode;
  const int agent = up ? msg.src : msg.dst;
  FEDRL_CHECK(up != (msg.src == kServerNode));
  FEDRL_CHECK(agent >= 0 && agent < static_cast<int>(m.agents.size()));
  count_sent(msg);
  auto t = std::make_shared<Impl::Transfer>();
  t->msg = std::move(msg);
  t->on_delivery = std::move(on_delivery);
  t->on_lost = std::move(on_lost);
  t->agent = agent;
  t->up = up;
  t->seq = m.next_seq++;
  m.start_attempt(sim, std::move(t));
}

void SimgridNetwork::advance_until(Simulation& sim, Time limit) {
  Impl& m = *impl_;
  if (m.live == 0) return;
  m.run(limit == kTimeNever ? -1.0 : to_seconds(limit));
  // Run to the end of the clock with comms in flight and none completed: they never will (a
  // bandwidth profile that stays at 0, say). An error rather than a kernel spinning for ever.
  if (limit == kTimeNever && m.done.empty() && m.live > 0)
    throw std::runtime_error("simgrid: " + std::to_string(m.live) +
                             " transfers in flight never complete (SimGrid reached the end of "
                             "fedrl's clock without finishing any)");
  m.flush(sim, limit);
}

Time SimgridNetwork::worst_delivery(int agent, bool up, std::uint64_t wire_bytes) const {
  Impl& m = *impl_;
  if (m.routes.empty()) {
    for (const sg4::Host* h : m.agents) {
      for (bool to_server : {true, false}) {
        std::vector<sg4::Link*> links;
        double latency = 0.0;
        (to_server ? h : m.server)->route_to(to_server ? m.server : h, links, &latency);
        double narrowest = std::numeric_limits<double>::infinity();
        for (const sg4::Link* l : links) narrowest = std::min(narrowest, l->get_bandwidth());
        m.routes.emplace_back(latency, narrowest);
      }
    }
  }
  const auto& [latency, bandwidth] = m.routes[static_cast<std::size_t>(2 * agent + (up ? 0 : 1))];
  const double flows = 4.0 * static_cast<double>(m.agents.size());
  return from_seconds(latency + flows * static_cast<double>(wire_bytes) / bandwidth);
}

bool SimgridNetwork::busy() const { return impl_->live > 0; }

}  // namespace fedrl

// The module's entry point (network/simgrid_module.hpp). A module built for another layout of the
// shared types refuses (nullptr) rather than misreading them.
extern "C" __attribute__((visibility("default"))) fedrl::NetworkModel* fedrl_simgrid_network_create(
    int abi, const fedrl::NetworkSpec& spec, int n_agents, std::uint64_t seed) {
  if (abi != fedrl::kSimgridModuleAbi) return nullptr;
  return new fedrl::SimgridNetwork(spec, n_agents, seed);
}
