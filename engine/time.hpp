// Simulated time: a signed 64-bit count of nanoseconds. No floating point in the clock.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

namespace fedrl {

using Time = std::int64_t;  // nanoseconds

inline constexpr Time kTimeNever = std::numeric_limits<Time>::max();

constexpr Time nanoseconds(std::int64_t v) { return v; }
constexpr Time microseconds(std::int64_t v) { return v * 1000; }
constexpr Time milliseconds(std::int64_t v) { return v * 1000 * 1000; }
// Rounds to the nearest nanosecond; the caller guarantees the value fits.
inline Time from_seconds(double s) { return static_cast<Time>(std::llround(s * 1e9)); }
inline Time from_milliseconds(double ms) { return static_cast<Time>(std::llround(ms * 1e6)); }
inline double to_seconds(Time t) { return static_cast<double>(t) * 1e-9; }

}  // namespace fedrl
