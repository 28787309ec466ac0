// Random streams. One root seed; every entity draws from its own stream derived from
// (root seed, entity id, purpose), so adding an entity leaves every other stream unchanged.
// The generator is xoshiro256**, seeded through SplitMix64. The distributions are our own code
// (std:: distributions differ between standard libraries); their exact values are pinned in
// tests/engine_test.cpp.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

namespace fedrl {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0);
  // The stream for (root, entity, purpose). Entity ids are small integers (agent index, link
  // index, ...); purpose names what the draws are for ("episodes", "eval", "attack", ...).
  static Rng stream(std::uint64_t root, std::uint64_t entity, std::string_view purpose);

  std::uint64_t next_u64();
  // Uniform in [0, 1) with 53 random bits.
  double uniform();
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), unbiased (Lemire's method). n > 0.
  std::uint64_t uniform_int(std::uint64_t n);
  // Standard normal by the Box-Muller transform (one value per call, no hidden cache).
  double normal();
  double normal(double mean, double stddev) { return mean + stddev * normal(); }
  // Index drawn with probability proportional to weights[i] (non-negative, positive sum).
  std::size_t categorical(const double* weights, std::size_t n);
  std::size_t categorical(const std::vector<double>& w) { return categorical(w.data(), w.size()); }
  // Exponential with the given mean.
  double exponential(double mean);

  // Bounds of the draws above, exact for this implementation (the smallest 1 - uniform() is
  // 2^-53): |normal()| <= normal_max() = sqrt(106 ln 2) = 8.57..., and exponential(mean) lies in
  // [0, mean * exponential_max()], exponential_max() = 53 ln 2 = 36.7... (0 is drawn too).
  static double normal_max();
  static double exponential_max();

 private:
  std::uint64_t s_[4];
};

// Hash of a purpose string (FNV-1a 64), used in stream derivation.
std::uint64_t purpose_hash(std::string_view purpose);

}  // namespace fedrl
