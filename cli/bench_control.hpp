// `fedrl bench`: the control tasks' cases (bench_control.cpp).
#pragma once

#include <cstdint>

namespace fedrl {

// Prints the control tasks' steps per second and the shipped CartPole run's wall time; quick: a
// tenth of the work. Adds to `checksum` what keeps the work from being optimised away.
void bench_control(bool quick, std::uint64_t& checksum);

}  // namespace fedrl
