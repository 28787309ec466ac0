// Simulated time: a signed 64-bit count of nanoseconds. No floating point in the clock.
//
// The clock holds 2^63 - 1 ns, about 292 years. Every duration given in seconds enters the clock
// through from_seconds / seconds_to_time (the one place that converts and refuses what does not
// fit), and every sum of times through add_time: a run whose simulated time would leave the
// clock's range throws ClockOverflow instead of wrapping around.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>

#include "engine/fmath.hpp"

namespace fedrl {

using Time = std::int64_t;  // nanoseconds

inline constexpr Time kTimeNever = std::numeric_limits<Time>::max();

// The largest number of seconds accepted for a duration or a time: 9223372036 s, about 292.27
// years (the clock's end, 2^63 - 1 ns, is 0.85 s later).
inline constexpr double kClockMaxSeconds = 9223372036.0;
// The smallest positive duration the clock holds: 0.5 ns rounds to 1 ns.
inline constexpr double kClockMinPositiveSeconds = 5e-10;

// Simulated time would leave the clock's range (the durations of a run add up past it).
class ClockOverflow : public std::overflow_error {
 public:
  using std::overflow_error::overflow_error;
};

constexpr Time nanoseconds(std::int64_t v) { return v; }
constexpr Time microseconds(std::int64_t v) { return v * 1000; }
constexpr Time milliseconds(std::int64_t v) { return v * 1000 * 1000; }

// s seconds on the clock, rounded to the nearest nanosecond; nullopt if s is not finite or
// |s| > kClockMaxSeconds.
inline std::optional<Time> seconds_to_time(double s) {
  if (!(std::fabs(s) <= kClockMaxSeconds)) return std::nullopt;  // also NaN
  return static_cast<Time>(fm::llround(s * 1e9));
}
// The same; throws ClockOverflow if s does not fit.
inline Time from_seconds(double s) {
  if (auto t = seconds_to_time(s)) return *t;
  throw ClockOverflow("a duration beyond the clock's range (about 292 years)");
}
inline double to_seconds(Time t) { return static_cast<double>(t) * 1e-9; }

// a + b for times and durations >= 0; throws ClockOverflow if the sum would pass kTimeNever.
inline Time add_time(Time a, Time b) {
  Time sum = 0;
  if (__builtin_add_overflow(a, b, &sum) || sum == kTimeNever)
    throw ClockOverflow("simulated time would pass the clock's end (2^63 - 1 ns, about 292 years)");
  return sum;
}
// d * n for a duration d >= 0 and a count n >= 0; throws ClockOverflow past the clock's range.
inline Time mul_time(Time d, std::int64_t n) {
  Time prod = 0;
  if (__builtin_mul_overflow(d, n, &prod) || prod == kTimeNever)
    throw ClockOverflow("a duration would pass the clock's end (2^63 - 1 ns, about 292 years)");
  return prod;
}

}  // namespace fedrl
