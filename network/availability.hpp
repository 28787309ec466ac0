// When agents are offline: per agent, offline windows [from, to) in simulated time, happening once
// or repeating with a period (from network.availability_trace, scenarios/traces.hpp). An offline
// agent neither trains nor sends, and its links carry nothing: the federation pauses its episodes
// and cross-evaluations (finish) and begins none while it is offline (online_at); the analytic
// network treats a window like an outage of both of its links (overlap). The simgrid model takes
// no availability (scenarios refuse it there).
#pragma once

#include <optional>
#include <utility>
#include <vector>

#include "engine/time.hpp"

namespace fedrl {

struct Availability {
  // 0: every window happens once. > 0: window [a, b) (0 <= a < b <= period) happens at
  // [c * period + a, c * period + b) for c = 0, 1, 2, ...
  Time period = 0;
  // Per agent, sorted and disjoint (windows may touch). Empty, or fewer entries than agents:
  // the agents without an entry are always online.
  std::vector<std::vector<std::pair<Time, Time>>> offline;

  bool empty() const;
  // t if the agent is online at t, else the end of the offline stretch that holds t (windows
  // that touch are one stretch). Throws ClockOverflow if that end is past the clock's range (a
  // periodic window that begins within it and ends beyond it lasts to its end).
  Time online_at(int agent, Time t) const;
  // When `work` of online time begun at `start` is done: offline time does not count (an
  // episode in progress pauses while its agent is offline). Throws ClockOverflow past the clock.
  Time finish(int agent, Time start, Time work) const;
  // The end of the last offline window of the agent that overlaps [from, to] (a message sent or
  // in flight while it is offline), or nullopt if none does; ClockOverflow if it ends past the
  // clock's range.
  std::optional<Time> overlap(int agent, Time from, Time to) const;

 private:
  // The first window occurrence [a, b) of the agent with b > t, or nullopt.
  std::optional<std::pair<Time, Time>> next_window(int agent, Time t) const;
};

}  // namespace fedrl
