// A discrete-event simulation: an integer clock and a queue of handlers. No global state: a
// Simulation is an object, and many can live in one process (one per thread at most).
#pragma once

#include <cstdint>
#include <functional>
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

  Simulation() = default;
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  Time now() const { return now_; }

  // Schedules `h` at absolute time `at` (>= now()).
  EventId schedule_at(Time at, Handler h);
  // Schedules `h` `delay` (>= 0) after now(); throws ClockOverflow if that is past the clock's end.
  EventId schedule_in(Time delay, Handler h) {
    return schedule_at(add_time(now_, delay), std::move(h));
  }
  // Returns true if the event was pending and is now cancelled.
  bool cancel(EventId id);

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
  };
  bool pop_next(Time limit, Handler& out);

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
};

}  // namespace fedrl
