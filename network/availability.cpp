#include "network/availability.hpp"

#include <algorithm>

#include "engine/check.hpp"

namespace fedrl {

bool Availability::empty() const {
  return std::all_of(offline.begin(), offline.end(), [](const auto& w) { return w.empty(); });
}

std::optional<std::pair<Time, Time>> Availability::next_window(int agent, Time t) const {
  if (agent < 0 || agent >= static_cast<int>(offline.size())) return std::nullopt;
  const auto& w = offline[static_cast<std::size_t>(agent)];
  if (w.empty()) return std::nullopt;
  const auto after = [](Time r) {
    return [r](const std::pair<Time, Time>& x) { return x.second > r; };
  };
  if (period <= 0) {
    auto it = std::find_if(w.begin(), w.end(), after(t));
    if (it == w.end()) return std::nullopt;
    return *it;
  }
  const Time cycle = t / period;
  Time base = 0;
  if (__builtin_mul_overflow(cycle, period, &base)) return std::nullopt;
  auto it = std::find_if(w.begin(), w.end(), after(t - base));
  if (it == w.end()) {
    if (__builtin_add_overflow(base, period, &base)) return std::nullopt;
    it = w.begin();
  }
  Time a = 0, b = 0;
  if (__builtin_add_overflow(base, it->first, &a)) return std::nullopt;  // begins past the clock
  // A window that begins within the clock's range but ends past it lasts to the clock's end (it
  // is not dropped: the agent stays offline).
  if (__builtin_add_overflow(base, it->second, &b)) b = kTimeNever;
  return std::make_pair(a, b);
}

Time Availability::online_at(int agent, Time t) const {
  // Terminates: validation refuses a periodic agent that is offline for its whole period.
  for (auto w = next_window(agent, t); w && w->first <= t; w = next_window(agent, t)) t = w->second;
  if (t == kTimeNever) throw ClockOverflow("an agent offline until past the clock's end");
  return t;
}

Time Availability::finish(int agent, Time start, Time work) const {
  FEDRL_CHECK(work >= 0);
  Time t = online_at(agent, start);
  for (;;) {
    const auto w = next_window(agent, t);
    const Time end = add_time(t, work);
    if (!w || w->first >= end) return end;
    FEDRL_CHECK(w->first > t);  // t is online
    work -= w->first - t;
    t = online_at(agent, w->second);
  }
}

std::optional<Time> Availability::overlap(int agent, Time from, Time to) const {
  std::optional<Time> end;
  for (auto w = next_window(agent, from); w && w->first <= to; w = next_window(agent, w->second)) {
    if (w->second == kTimeNever) throw ClockOverflow("an agent offline until past the clock's end");
    end = w->second;
  }
  return end;
}

}  // namespace fedrl
