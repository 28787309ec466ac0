// A discrete-event simulation: an integer clock and a queue of handlers. No global state: a
// Simulation is an object, and many can live in one process (one per thread at most).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "engine/event_queue.hpp"
#include "engine/time.hpp"
#include "engine/trace.hpp"

namespace fedrl {

// Identifies a scheduled event for cancellation. Stale ids (the event ran or was cancelled) are
// harmless: cancel() returns false.
struct EventId {
  std::uint32_t slot = 0;
  std::uint64_t seq = ~std::uint64_t{0};
};

class Simulation;
class WorkerPool;

// Whether an event may read what deferred work changes (Simulation::defer): then the deferred jobs
// pending at its time complete before it runs, as if its handler called complete_deferred() first.
enum class Sync : bool { kNone, kCompleteDeferred };

// A place in the order of events at equal times (Simulation::reserve).
struct Ticket {
  std::uint64_t seq = ~std::uint64_t{0};
};

// An external model with its own notion of time (e.g. a flow-level network simulator). Before
// the kernel runs the next event at time t, it lets the co-simulator advance to at most t; the
// co-simulator may schedule events at times in [now, t] (they run before t's events if earlier,
// after those already queued at an equal time).
class CoSimulator {
 public:
  virtual ~CoSimulator() = default;
  // Advance internal time to at most `limit` (kTimeNever: until something completes).
  virtual void advance_until(Simulation& sim, Time limit) = 0;
  // True while it holds work that may still produce events.
  virtual bool busy() const = 0;
};

class Simulation {
 public:
  using Handler = std::function<void()>;

  Simulation();
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  Time now() const { return now_; }

  // Schedules `h` at absolute time `at` (>= now()).
  EventId schedule_at(Time at, Handler h, Sync sync = Sync::kNone);
  // Schedules `h` `delay` (>= 0) after now(); throws ClockOverflow if that is past the clock's end.
  EventId schedule_in(Time delay, Handler h, Sync sync = Sync::kNone) {
    return schedule_at(add_time(now_, delay), std::move(h), sync);
  }
  // Returns true if the event was pending and is now cancelled.
  bool cancel(EventId id);
  // Takes the place an event scheduled now would have among events at its time, for one
  // scheduled later with schedule_reserved (once per ticket): it runs where it would have run
  // had it been scheduled at reserve() time. The event must not be earlier than the last event
  // run, in (time, place) order (checked).
  Ticket reserve();
  EventId schedule_reserved(Ticket t, Time at, Handler h, Sync sync = Sync::kNone);

  // Deferred work: a handler that has a costly computation whose inputs and effects belong to
  // one entity may defer it instead of running it in place. `work` (may be empty) runs later,
  // maybe on another thread and at once with other deferred work, so it must touch only that
  // entity's state; `then` runs on this thread, in the order the jobs were deferred, and carries
  // the results into the simulation (records, schedule_reserved with a ticket reserved when
  // deferring). Deferred jobs complete all together, at the time they were deferred: before the
  // next event scheduled after the first of them was deferred or later in time, before an event
  // scheduled with Sync::kCompleteDeferred, before run() or run_until() returns, and when
  // complete_deferred() is called. The caller must schedule every event of its own that may read
  // what deferred work changes with Sync::kCompleteDeferred (or call complete_deferred() first in
  // it): then the runs are those of the work done in place, on any number of workers.
  void defer(Handler work, Handler then);
  void complete_deferred();
  bool has_deferred() const { return !deferred_.empty(); }
  // Threads for deferred work (1: this thread alone, the default).
  void set_workers(int n);
  int workers() const;
  // The threads for data-parallel loops of handlers (engine/workers.hpp); null: one worker.
  WorkerPool* pool() { return pool_.get(); }

  // Runs events until the queue is empty or stop() is called.
  void run() { run_until(kTimeNever); }
  // Runs every event with time <= limit, then sets now() = limit (if limit is not kTimeNever
  // and the run was not stopped).
  void run_until(Time limit);
  // Ends the current run() / run_until() after the handler that calls it returns.
  void stop() { stopped_ = true; }
  bool stopped() const { return stopped_; }

  std::uint64_t events_executed() const { return executed_; }
  // Time of the last event run (0 before any); unlike now(), not moved by run_until's limit.
  Time last_event_time() const { return last_event_; }
  std::size_t pending() const { return live_; }
  // True while events are pending or the co-simulator holds work that may produce some.
  bool has_work() const { return live_ > 0 || (cosim_ != nullptr && cosim_->busy()); }

  TraceSink& trace() { return trace_; }
  const TraceSink& trace() const { return trace_; }

  void set_co_simulator(CoSimulator* c) { cosim_ = c; }

 private:
  struct Slot {
    std::uint64_t seq = ~std::uint64_t{0};
    Handler handler;
    Sync sync = Sync::kNone;
  };
  bool pop_next(Time limit, Handler& out);
  EventId place(std::uint32_t slot, std::uint64_t seq, Handler h, Sync sync);
  std::uint32_t take_slot();

  Time now_ = 0;
  Time last_event_ = 0;
  EventQueue<std::uint32_t> queue_;
  std::vector<Slot> slots_;
  std::vector<std::uint32_t> free_slots_;
  std::uint64_t executed_ = 0;
  std::size_t live_ = 0;
  bool stopped_ = false;
  TraceSink trace_;
  CoSimulator* cosim_ = nullptr;
  struct Deferred {
    Handler work, then;
  };
  std::vector<Deferred> deferred_;
  Time deferred_at_ = 0;              // when the first pending job was deferred
  std::uint64_t deferred_seq_ = 0;    // the seq an event scheduled then would have had
  std::unique_ptr<WorkerPool> pool_;  // null: one worker
};

}  // namespace fedrl
