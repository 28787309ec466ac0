#include "network/simgrid_network.hpp"

#include <fmt/core.h>
#include <malloc.h>
#include <xbt/log.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <simgrid/Exception.hpp>
#include <simgrid/kernel/ProfileBuilder.hpp>
#include <simgrid/kernel/resource/Action.hpp>
#include <simgrid/kernel/routing/NetZoneImpl.hpp>
#include <simgrid/s4u.hpp>
#include <sstream>
#include <typeinfo>
#include <unordered_map>

#include "engine/check.hpp"
#include "engine/rng.hpp"
#include "network/link_params.hpp"
#include "network/network_spec.hpp"
#include "network/platform_scan.hpp"
#include "network/simgrid_module.hpp"
#include "engine/input_error.hpp"

namespace sg4 = simgrid::s4u;

namespace fedrl {

namespace {
std::atomic<bool> g_engine_claimed{false};
// Completion handler of the network whose comms the engine runs (one per process, see header).
std::function<void(const simgrid::kernel::resource::Action&)> g_on_action_end;
// SimGrid's run loop returns once this set is non-empty (the mechanism DAG schedulers use when an
// activity cannot start); the completion callback puts a marker in it so that
// Engine::run_until() stops at every completion date. The marker is never dereferenced.
std::set<sg4::Activity*> g_stop_marks;

// SimGrid settings the model fixes (a platform file's <config> cannot change them). Exact fair
// sharing: CM02 without reverse (ACK) traffic or model factors, and a TCP window so large that its
// bound gamma / (2 * latency) never binds (TCP-gamma 0 is not "no bound" in 3.32: it mis-rates
// all but one of simultaneous flows). Small stacks for the transfer actors (below).
constexpr std::pair<const char*, const char*> kFixedConfig[] = {
    {"network/model", "CM02"},           {"network/crosstraffic", "0"},
    {"network/TCP-gamma", "1e20"},       {"network/latency-factor", "1.0"},
    {"network/bandwidth-factor", "1.0"}, {"contexts/stack-size", "256"},
    {"contexts/guard-size", "0"}};

// malloc's mmap threshold while a transfer actor's 256 KiB stack is allocated, and otherwise
// (glibc's own dynamic threshold stops at 32 MiB; setting one fixes it).
constexpr int kStackMapThreshold = 128 * 1024;
constexpr int kHeapMapThreshold = 32 * 1024 * 1024;

// The end of fedrl's clock in seconds (int64 ns), where an unbounded SimGrid run stops.
constexpr double kFarSeconds = 9.2e9;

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
    sg4::CommPtr direct;    // a maestro comm, held until its completion is flushed
  };
  struct Done {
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
  // Comms in flight by their kernel activity (what a network action names), and the number of
  // attempts started and not yet completed (their comm may not exist yet: see start_attempt).
  std::unordered_map<const void*, std::shared_ptr<Transfer>> in_flight;
  std::size_t live = 0;
  std::size_t direct_live = 0;  // maestro comms in flight
  std::size_t direct_max = 0;   // spec.simgrid_direct_comms
  std::vector<Done> done;
  std::vector<sg4::Mailbox*> mailbox;  // 2 * agent (up), 2 * agent + 1 (down)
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
      const LinkDraw u = draw_link(spec.latency[i], spec.link_bandwidth(i, true), seed, i, true);
      const LinkDraw d = draw_link(spec.latency[i], spec.link_bandwidth(i, false), seed, i, false);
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
    const std::string& file = spec.platform;
    const std::vector<PlatformTag> tags = [&] {
      std::ifstream in(file);
      std::stringstream ss;
      ss << in.rdbuf();
      return scan_platform_tags(ss.str());
    }();
    auto refuse = [&](int line, const std::string& what) -> InputError {
      return InputError("network.platform: " + file + (line > 0 ? ":" + std::to_string(line) : "") +
                        ": " + what);
    };
    // What SimGrid would abort on while building the platform, and what fedrl does not model.
    std::map<std::string, int> link_line, host_state, link_state;
    for (const PlatformTag& t : tags) {
      const std::string id = t.attr("id");
      if (t.name == "link" || t.name == "backbone") {
        auto [it, fresh] = link_line.emplace(id, t.line);
        if (!fresh)
          throw refuse(t.line, "expected distinct link ids, found link \"" + id +
                                   "\" a second time (first at line " + std::to_string(it->second) +
                                   ")");
        if (!t.attr("state_file").empty()) link_state.emplace(id, t.line);
      }
      if ((t.name == "host" || t.name == "peer") && !t.attr("state_file").empty())
        host_state.emplace(id, t.line);
      if (t.name == "trace_connect" && t.attr("kind") == "HOST_AVAIL")
        host_state.emplace(t.attr("element"), t.line);
      if (t.name == "trace_connect" && t.attr("kind") == "LINK_AVAIL")
        throw refuse(t.line, "link \"" + t.attr("element") +
                                 "\" has a state profile (trace_connect LINK_AVAIL), which SimGrid "
                                 "3.32 cannot apply (it aborts: the link is sealed); fedrl refuses "
                                 "link failures from platform files (put outages on the generated "
                                 "star with network.outages)");
    }
    warn_config(tags, file);
    try {
      engine->load_platform(file);
    } catch (const std::exception& e) {
      throw InputError("network.platform: expected a SimGrid platform file, found " + file + " (" +
                       e.what() + ")");
    }
    auto host = [&](const std::string& name, const std::string& key) {
      sg4::Host* h = engine->host_by_name_or_null(name);
      if (h == nullptr)
        throw InputError(key + ": expected a host of " + file + ", found \"" + name + "\"");
      return h;
    };
    server = host(spec.server_host, "network.server_host");
    for (int i = 0; i < n; ++i) agents.push_back(host(spec.hosts[i], "network.hosts"));
    engine->seal_platform();  // routing tables (Floyd, Dijkstra, Vivaldi, ...) exist from here

    // Routes between the server and every agent's host, checked now rather than when a transfer
    // meets them (SimGrid aborts then).
    std::vector<const sg4::Host*> used = {server};  // in a fixed order, for the messages
    for (const sg4::Host* a : agents)
      if (std::find(used.begin(), used.end(), a) == used.end()) used.push_back(a);
    std::vector<sg4::NetZone*> zones = {engine->get_netzone_root()};
    for (std::size_t k = 0; k < zones.size(); ++k)
      for (sg4::NetZone* c : zones[k]->get_children()) zones.push_back(c);
    for (sg4::NetZone* z : zones) {
      // routing="None": SimGrid's EmptyZone (its class is not exported), whose routes between two
      // of its hosts abort. (A lone host is its zone's gateway and needs none.)
      if (std::string(typeid(*z->get_impl()).name()).find("EmptyZone") == std::string::npos)
        continue;
      const std::vector<sg4::Host*> in_zone = z->get_all_hosts();
      if (in_zone.size() < 2) continue;
      for (const sg4::Host* h : used)
        if (std::find(in_zone.begin(), in_zone.end(), h) != in_zone.end())
          throw refuse(0,
                       "expected routes between the server and the agents' hosts, found host \"" +
                           h->get_name() + "\" in zone \"" + z->get_name() +
                           "\" with routing=\"None\", which routes nothing");
    }
    for (const sg4::Host* h : used) {
      auto it = host_state.find(h->get_name());
      if (it != host_state.end())
        throw refuse(it->second, "host \"" + h->get_name() +
                                     "\" has a state profile: fedrl does not model host failures "
                                     "(put outages on the generated star with network.outages)");
    }
    std::set<std::pair<const sg4::Host*, const sg4::Host*>> checked;
    for (int i = 0; i < n; ++i) {
      for (bool up : {true, false}) {
        const sg4::Host* from = up ? agents[i] : server;
        const sg4::Host* to = up ? server : agents[i];
        if (!checked.insert({from, to}).second) continue;
        std::vector<sg4::Link*> links;
        double latency = 0;
        from->route_to(to, links, &latency);
        const std::string between = "the route from \"" + from->get_name() + "\" to \"" +
                                    to->get_name() + "\" (agent " + std::to_string(i) + ")";
        if (links.empty() && !(latency > 0))
          throw refuse(0,
                       "expected a route from every agent's host to the server's and back, "
                       "found none from \"" +
                           from->get_name() + "\" to \"" + to->get_name() + "\" (agent " +
                           std::to_string(i) + ")");
        for (const sg4::Link* l : links) {
          auto line = link_line.find(l->get_name());
          const int at = line == link_line.end() ? 0 : line->second;
          if (!(l->get_bandwidth() > 0))
            throw refuse(at, "expected links of bandwidth > 0, found link \"" + l->get_name() +
                                 "\" of bandwidth 0 on " + between);
          if (l->get_sharing_policy() == sg4::Link::SharingPolicy::WIFI)
            throw refuse(at, "link \"" + l->get_name() + "\" on " + between +
                                 " is a WIFI link, which the simgrid model does not support");
          auto st = link_state.find(l->get_name());
          if (st != link_state.end())
            throw refuse(st->second, "link \"" + l->get_name() + "\" on " + between +
                                         " has a state profile: fedrl refuses link failures from "
                                         "platform files (put outages on the generated star "
                                         "with network.outages)");
        }
      }
    }
  }

  // The file's <config> is honoured except for the settings the model fixes (exact fair sharing,
  // the actors' stacks): a file value for one of those is overridden, with a warning.
  void warn_config(const std::vector<PlatformTag>& tags, const std::string& file) {
    bool in_config = false;
    for (const PlatformTag& t : tags) {
      if (t.name == "config") in_config = true;
      if (t.name != "prop") {
        if (t.name != "config") in_config = false;
        continue;
      }
      if (!in_config) continue;
      const std::string key = t.attr("id");
      for (const auto& [k, v] : kFixedConfig)
        if (key == k && t.attr("value") != v)
          fmt::print(stderr,
                     "fedrl: warning: {}:{}: <config> {} = \"{}\" is overridden by the simgrid "
                     "model's {} (network/README.md)\n",
                     file, t.line, key, t.attr("value"), v);
    }
  }

  // Runs SimGrid to `until_s` seconds (negative: until the next completion), stopping early at
  // the first completion date; completions land in `done`.
  void run(double until_s) {
    // "Until the next completion" is a run to the end of fedrl's clock: SimGrid's unbounded run()
    // refuses to stop at a completion while actors (the transfer pools) are alive.
    const double target = until_s < 0 ? kFarSeconds : until_s;
    g_stop_marks.clear();
    // SimGrid 3.32's run_until ends after any step that lands within 1e-5 s of its target (the end
    // of a latency phase, say), short of it and with no completion: go on until the target or a
    // completion, so that a comm completing in between is delivered at its own date, before the
    // kernel's events at the target. (SimGrid refuses targets in its past.)
    while (sg4::Engine::get_clock() < target && g_stop_marks.empty()) engine->run_until(target);
    g_stop_marks.clear();
  }

  // A network action ended (at SimGrid's current clock, inside its solve step): the comm
  // completed or failed. Runs before SimGrid's run loop decides whether to go on, so the mark
  // stops it at this date.
  void on_action_end(const simgrid::kernel::resource::Action& a) {
    using State = simgrid::kernel::resource::Action::State;
    const State st = a.get_state();
    if (st != State::FINISHED && st != State::FAILED) return;
    auto it = in_flight.find(a.get_activity());
    if (it == in_flight.end()) return;
    if (it->second->direct) --direct_live;
    done.push_back(Done{std::move(it->second), st == State::FAILED, sg4::Engine::get_clock()});
    in_flight.erase(it);
    --live;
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
      d.t->direct = nullptr;  // released here, outside SimGrid's callbacks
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
    // Bring SimGrid's clock to now (it lags while it has nothing in flight: advance_until is not
    // called then). Completions on the way, if any, are delivered now.
    const double now_s = to_seconds(s.now());
    while (sg4::Engine::get_clock() < now_s) {
      run(now_s);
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
    ++live;
    // While few comms are in flight, a maestro sendto (SimGrid's direct host-to-host comm). Beyond
    // that, a mailbox transfer between two actors, one on each host, woken now and run by SimGrid
    // at this same date (before its clock moves): the sender puts, the receiver gets, both wait.
    // SimGrid 3.32 keeps every maestro-started (detached) comm in one list and scans all of it at
    // each completion, which is quadratic in the comms in flight; a waited comm is only in its two
    // actors' lists, but costs a few actor switches. Route, latency and sharing are the same, so
    // are the completion dates.
    if (direct_live < direct_max) {
      ++direct_live;
      t->direct = sg4::Comm::sendto_init(from, to);
      t->direct->set_payload_size(t->msg.wire_bytes);
      t->direct->start();
      in_flight.emplace(t->direct->get_impl(), t);
      g_stop_marks.clear();  // starting may register the comm there; only completions stop runs
      return;
    }
    const int agent_pool = t->agent;
    const int server_pool = static_cast<int>(agents.size());
    dispatch(t->up ? agent_pool : server_pool, from, true, t);
    dispatch(t->up ? server_pool : agent_pool, to, false, t);
  }

  // Transfer actors: a pool per host (agents 0..n-1, the server n) of suspended actors, resumed
  // with a job: one end of one transfer; then they return to their pool. Reusing them keeps SimGrid
  // from creating (and allocating a stack for) two actors per message.
  struct Worker {
    sg4::ActorPtr actor;  // suspended while idle, resumed with a job
    std::shared_ptr<Transfer> job;
    bool send = false;
    int pool = 0;
  };
  std::vector<std::unique_ptr<Worker>> workers;
  std::vector<std::vector<Worker*>> idle;

  void dispatch(int pool, sg4::Host* host, bool send, std::shared_ptr<Transfer> t) {
    Worker* w;
    if (idle[pool].empty()) {
      workers.push_back(std::make_unique<Worker>());
      w = workers.back().get();
      w->pool = pool;
      // The actor's stack (SimGrid callocs it when it has no guard page) is a fresh mapping,
      // which calloc does not clear and the kernel backs only where it is touched: a heap stack
      // would be cleared in full (at 64 KiB, 1.3 GB of page faults for 10,000 agents). Other
      // allocations stay on the heap (mapping each large one costs a page fault per page).
      mallopt(M_MMAP_THRESHOLD, kStackMapThreshold);
      w->job = std::move(t);
      w->send = send;
      w->actor = sg4::Actor::create(send ? "tx" : "rx", host, [this, w] { work(*w); });
      mallopt(M_MMAP_THRESHOLD, kHeapMapThreshold);
      return;
    }
    w = idle[pool].back();
    idle[pool].pop_back();
    w->job = std::move(t);
    w->send = send;
    w->actor->resume();
  }

  // A worker's life: its job, then idle (suspended) until dispatch gives it the next one.
  void work(Worker& w) {
    for (;;) {
      std::shared_ptr<Transfer> t = std::move(w.job);
      sg4::Mailbox* box = mailbox[2 * t->agent + (t->up ? 0 : 1)];
      try {
        if (w.send) {
          sg4::CommPtr c = box->put_init(t.get(), t->msg.wire_bytes);
          c->start();
          in_flight.emplace(c->get_impl(), t);
          t.reset();
          c->wait();
        } else {
          t.reset();
          box->get<Transfer>();
        }
      } catch (const simgrid::NetworkFailureException&) {  // reported by on_action_end
      }
      idle[w.pool].push_back(&w);
      sg4::this_actor::suspend();
    }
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

bool SimgridNetwork::busy() const { return impl_->live > 0; }

}  // namespace fedrl

// The module's entry point (network/simgrid_module.hpp). A module built for another layout of the
// shared types refuses (nullptr) rather than misreading them.
extern "C" __attribute__((visibility("default"))) fedrl::NetworkModel* fedrl_simgrid_network_create(
    int abi, const fedrl::NetworkSpec& spec, int n_agents, std::uint64_t seed) {
  if (abi != fedrl::kSimgridModuleAbi) return nullptr;
  return new fedrl::SimgridNetwork(spec, n_agents, seed);
}
