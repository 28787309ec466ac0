#include "network/simgrid_network.hpp"

#include <fmt/core.h>
#include <xbt/log.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <set>
#include <simgrid/kernel/ProfileBuilder.hpp>
#include <simgrid/s4u.hpp>
#include <unordered_map>

#include "engine/check.hpp"
#include "engine/rng.hpp"
#include "network/link_params.hpp"
#include "network/network_spec.hpp"
#include "scenarios/input_error.hpp"

namespace sg4 = simgrid::s4u;

namespace fedrl {

namespace {
std::atomic<bool> g_engine_claimed{false};
// Completion handler of the network whose comms the engine runs (one per process, see header).
std::function<void(const sg4::Activity&)> g_on_completion;
// SimGrid's run loop returns once this set is non-empty (the mechanism DAG schedulers use when an
// activity cannot start); the completion callback puts a marker in it so that
// Engine::run_until() stops at every completion date. The marker is never dereferenced.
std::set<sg4::Activity*> g_stop_marks;

// Seconds (SimGrid clock) to ns, rounded to nearest.
Time to_ns(double s) { return static_cast<Time>(std::llround(s * 1e9)); }
}  // namespace

struct SimgridNetwork::Impl {
  struct Transfer {
    Message msg;
    Deliver on_delivery;
    Lost on_lost;
    int agent = 0;
    bool up = true;
    bool dropped = false;  // this attempt's loss draw hit
    Time start = 0;
    std::uint64_t seq = 0;  // send order, to order completions at one date
  };
  struct InFlight {
    sg4::CommPtr comm;  // kept until flushed: released outside SimGrid's callbacks
    std::shared_ptr<Transfer> t;
  };
  struct Done {
    sg4::CommPtr comm;
    std::shared_ptr<Transfer> t;
    bool failed = false;
    double clock = 0.0;
  };

  SimgridNetwork& self;
  sg4::Engine* engine = nullptr;
  sg4::Host* server = nullptr;
  std::vector<sg4::Host*> agents;
  std::vector<double> loss;  // per agent
  std::vector<Rng> msg_rng;  // 2 * agent (up), 2 * agent + 1 (down)
  std::vector<Outage> outages;
  bool generated = true;
  bool reliable = true;
  Time rto = 0;
  Simulation* sim = nullptr;
  std::unordered_map<const sg4::Activity*, InFlight> in_flight;
  std::vector<Done> done;
  std::uint64_t next_seq = 0;

  explicit Impl(SimgridNetwork& s) : self(s) {}

  void build_star(const NetworkSpec& spec, int n, std::uint64_t seed) {
    auto* zone = sg4::create_star_zone("fedrl-star");
    server = zone->create_host("server", 1e9);
    auto* shared = zone->create_link("server-link", spec.server_bandwidth)
                       ->set_latency(spec.server_latency)
                       ->set_sharing_policy(sg4::Link::SharingPolicy::SHARED);
    zone->add_route(server->get_netpoint(), nullptr, nullptr, nullptr, {sg4::LinkInRoute(shared)},
                    true);
    std::vector<sg4::Link*> ups, downs;
    for (int i = 0; i < n; ++i) {
      const std::string name = fmt::format("agent-{}", i);
      auto* h = zone->create_host(name, 1e9);
      const LinkDraw u = draw_link(spec.latency[i], spec.bandwidth[i], seed, i, true);
      const LinkDraw d = draw_link(spec.latency[i], spec.bandwidth[i], seed, i, false);
      FEDRL_CHECK(u.bandwidth > 0 && d.bandwidth > 0);
      auto* up = zone->create_link(name + "-up", u.bandwidth)->set_latency(u.latency);
      auto* down = zone->create_link(name + "-down", d.bandwidth)->set_latency(d.latency);
      zone->add_route(h->get_netpoint(), nullptr, nullptr, nullptr, {sg4::LinkInRoute(up)}, false);
      zone->add_route(nullptr, h->get_netpoint(), nullptr, nullptr, {sg4::LinkInRoute(down)},
                      false);
      agents.push_back(h);
      ups.push_back(up);
      downs.push_back(down);
    }
    // Outage windows as state profiles: "date value" lines, 0 = off, 1 = on, no repetition.
    auto profile = [&](sg4::Link* l, auto&& covers) {
      std::vector<std::pair<Time, Time>> w;
      for (const Outage& o : outages)
        if (covers(o)) w.emplace_back(o.begin, o.end);
      if (w.empty()) return;
      std::sort(w.begin(), w.end());
      std::vector<std::pair<Time, Time>> merged;
      for (const auto& x : w)
        if (!merged.empty() && x.first <= merged.back().second)
          merged.back().second = std::max(merged.back().second, x.second);
        else
          merged.push_back(x);
      // Shortest round-trip decimals: SimGrid reads back exactly these dates.
      std::string text;
      for (const auto& [b, e] : merged)
        text += fmt::format("{} 0\n{} 1\n", to_seconds(b), to_seconds(e));
      l->set_state_profile(simgrid::kernel::profile::ProfileBuilder::from_string(
          l->get_name() + "-outages", text, -1));
    };
    profile(shared, [](const Outage& o) { return o.target == Outage::Target::kServer; });
    for (int i = 0; i < n; ++i) {
      profile(ups[i], [i](const Outage& o) {
        return o.target != Outage::Target::kServer && o.covers(i, true);
      });
      profile(downs[i], [i](const Outage& o) {
        return o.target != Outage::Target::kServer && o.covers(i, false);
      });
    }
    zone->seal();
  }

  void load_file(const NetworkSpec& spec, int n) {
    try {
      engine->load_platform(spec.platform);
    } catch (const std::exception& e) {
      throw InputError("network.platform: expected a SimGrid platform file, found " +
                       spec.platform + " (" + e.what() + ")");
    }
    auto host = [&](const std::string& name, const std::string& key) {
      sg4::Host* h = engine->host_by_name_or_null(name);
      if (h == nullptr)
        throw InputError(key + ": expected a host of " + spec.platform + ", found \"" + name +
                         "\"");
      return h;
    };
    server = host(spec.server_host, "network.server_host");
    for (int i = 0; i < n; ++i) agents.push_back(host(spec.hosts[i], "network.hosts"));
  }

  // Runs SimGrid to `until_s` seconds (negative: until the next completion), stopping early at
  // the first completion date; completions land in `done`.
  void run(double until_s) {
    if (until_s >= 0 && until_s <= sg4::Engine::get_clock()) return;  // SimGrid refuses the past
    g_stop_marks.clear();
    if (until_s < 0)
      engine->run();
    else
      engine->run_until(until_s);
    g_stop_marks.clear();
  }

  void on_completion(const sg4::Activity& a) {
    auto it = in_flight.find(&a);
    if (it == in_flight.end()) return;
    const bool failed = a.get_state() != sg4::Activity::State::FINISHED;
    done.push_back(Done{std::move(it->second.comm), std::move(it->second.t), failed,
                        sg4::Engine::get_clock()});
    in_flight.erase(it);
    g_stop_marks.insert(nullptr);
  }

  // Turns `done` into events at their completion times, clamped to [sim.now(), limit].
  void flush(Simulation& s, Time limit) {
    std::vector<Done> batch;
    batch.swap(done);
    std::stable_sort(batch.begin(), batch.end(), [](const Done& x, const Done& y) {
      return x.clock != y.clock ? x.clock < y.clock : x.t->seq < y.t->seq;
    });
    for (Done& d : batch) {
      Time at = std::max(s.now(), to_ns(d.clock));
      if (limit != kTimeNever) at = std::min(at, limit);
      auto t = d.t;
      if (!d.failed && !t->dropped) {
        s.schedule_at(at, [this, t] {
          self.count_delivered(t->msg);
          t->on_delivery(t->msg);
        });
      } else if (!reliable) {
        s.schedule_at(at, [this, t] {
          ++self.stats_.lost;
          t->on_lost(t->msg);
        });
      } else {
        Time retry = std::max(at, t->start + rto);
        if (generated)
          if (auto end = outage_overlap(outages, t->agent, t->up, at, at))
            retry = std::max(retry, *end);
        s.schedule_at(retry, [this, t, &s] {
          ++self.stats_.retransmissions;
          start_attempt(s, t);
        });
      }
    }
  }

  void start_attempt(Simulation& s, std::shared_ptr<Transfer> t) {
    // Bring SimGrid's clock to now (it lags while idle, or by SimGrid's 1e-5 s stop tolerance).
    const double now_s = to_seconds(s.now());
    if (sg4::Engine::get_clock() < now_s) {
      run(now_s);
      flush(s, s.now());
      if (sg4::Engine::get_clock() < now_s) run(now_s);  // a completion stopped it early
      flush(s, s.now());
    }
    t->start = s.now();
    if (generated) {
      // SimGrid 3.32 does not fail a comm started on a link that is off (it stalls until the
      // link is on again); such an attempt fails at once here, as if refused by the link.
      if (auto end = outage_overlap(outages, t->agent, t->up, s.now(), s.now())) {
        if (!reliable) {
          s.schedule_at(s.now(), [this, t] {
            ++self.stats_.lost;
            t->on_lost(t->msg);
          });
        } else {
          s.schedule_at(std::max(*end, s.now() + rto), [this, t, &s] {
            ++self.stats_.retransmissions;
            start_attempt(s, t);
          });
        }
        return;
      }
    }
    t->dropped = msg_rng[2 * t->agent + (t->up ? 0 : 1)].uniform() < loss[t->agent];
    sg4::Host* from = t->up ? agents[t->agent] : server;
    sg4::Host* to = t->up ? server : agents[t->agent];
    sg4::CommPtr c = sg4::Comm::sendto_init(from, to);
    c->set_payload_size(t->msg.wire_bytes);
    in_flight.emplace(c.get(), InFlight{c, t});
    c->start();
    g_stop_marks.clear();  // starting may register the comm there; only completions stop runs
  }
};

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
  FEDRL_CHECK(m.rto > 0);
  FEDRL_CHECK_EQ(spec.loss.size(), static_cast<std::size_t>(n_agents));
  m.loss = spec.loss;
  for (int i = 0; i < n_agents; ++i)
    for (bool up : {true, false})
      m.msg_rng.push_back(
          Rng::stream(seed, static_cast<std::uint64_t>(i), up ? "net.msg.up" : "net.msg.down"));

  xbt_log_control_set(spec.simgrid_log ? "root.thresh:warning" : "root.thresh:critical");
  m.engine = new sg4::Engine("fedrl");  // never deleted: SimGrid cannot re-create it
  // Exact fair sharing: CM02 without reverse (ACK) traffic or model factors, and a TCP window
  // so large that its bound gamma / (2 * latency) never binds. (TCP-gamma 0 is not "no bound"
  // in 3.32: it mis-rates all but one of simultaneous flows.)
  sg4::Engine::set_config("network/model:CM02");
  sg4::Engine::set_config("network/crosstraffic:0");
  sg4::Engine::set_config("network/TCP-gamma:1e20");
  sg4::Engine::set_config("network/latency-factor:1.0");
  sg4::Engine::set_config("network/bandwidth-factor:1.0");
  sg4::Activity::set_vetoed_activities(&g_stop_marks);
  sg4::Activity::on_completion_cb([](const sg4::Activity& a) {
    if (g_on_completion) g_on_completion(a);
  });
  if (m.generated)
    m.build_star(spec, n_agents, seed);
  else
    m.load_file(spec, n_agents);
  g_on_completion = [impl = impl_.get()](const sg4::Activity& a) { impl->on_completion(a); };
}

SimgridNetwork::~SimgridNetwork() {
  // Like any model, it must not be destroyed while its Simulation is still run (its events hold
  // it); the Simulation may already be gone, so it is not touched here.
  g_on_completion = nullptr;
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
  if (m.in_flight.empty()) return;
  m.run(limit == kTimeNever ? -1.0 : to_seconds(limit));
  m.flush(sim, limit);
}

bool SimgridNetwork::busy() const { return !impl_->in_flight.empty(); }

}  // namespace fedrl
