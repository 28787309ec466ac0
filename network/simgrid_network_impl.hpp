// The simgrid model's state and its co-simulation machinery (simgrid_network.hpp), shared by
// simgrid_network.cpp (the model's interface) and simgrid_platform.cpp (the platform: the
// generated star or a platform file, checked before SimGrid parses it). Only the simgrid module
// includes it.
#pragma once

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
#include "engine/fmath.hpp"
#include "engine/input_error.hpp"
#include "engine/rng.hpp"
#include "network/link_params.hpp"
#include "network/network_spec.hpp"
#include "network/platform_scan.hpp"
#include "network/simgrid_module.hpp"
#include "network/simgrid_network.hpp"

namespace sg4 = simgrid::s4u;

namespace fedrl {

// Shared by the simgrid model's files (one engine per process, see simgrid_network.hpp).
namespace simgrid_detail {
inline std::atomic<bool> g_engine_claimed{false};
// Completion handler of the network whose comms the engine runs (one per process, see header).
inline std::function<void(const simgrid::kernel::resource::Action&)> g_on_action_end;
// SimGrid's run loop returns once this set is non-empty (the mechanism DAG schedulers use when an
// activity cannot start); the completion callback puts a marker in it so that
// Engine::run_until() stops at every completion date. The marker is never dereferenced.
inline std::set<sg4::Activity*> g_stop_marks;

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
inline Time to_ns(double s) { return static_cast<Time>(fm::llround(s * 1e9)); }
}  // namespace simgrid_detail
using namespace simgrid_detail;  // (only the simgrid module's two files include this header)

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
  // Per route (2 * agent up, 2 * agent + 1 down): its latency and its narrowest link's bandwidth,
  // read from the platform at the first worst_delivery().
  std::vector<std::pair<double, double>> routes;

  explicit Impl(SimgridNetwork& s) : self(s) {}

  void build_star(const NetworkSpec& spec, int n, std::uint64_t seed);

  void load_file(const NetworkSpec& spec, int n);

  // The file's <config> is honoured except for the settings the model fixes (exact fair sharing,
  // the actors' stacks): a file value for one of those is overridden, with a warning.
  void warn_config(const std::vector<PlatformTag>& tags, const std::string& file);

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

}  // namespace fedrl
