#include "engine/rng.hpp"

#include <cmath>

#include "engine/check.hpp"

namespace fedrl {
namespace {
std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
inline std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
constexpr double kTwoPi = 6.283185307179586476925286766559;
}  // namespace

std::uint64_t purpose_hash(std::string_view purpose) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : purpose) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

Rng::Rng(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (auto& s : s_) s = splitmix64(x);
}

Rng Rng::stream(std::uint64_t root, std::uint64_t entity, std::string_view purpose) {
  std::uint64_t x = root;
  std::uint64_t k = splitmix64(x);
  x = k ^ (entity * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull);
  k = splitmix64(x);
  x = k ^ purpose_hash(purpose);
  return Rng(splitmix64(x));
}

std::uint64_t Rng::next_u64() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

std::uint64_t Rng::uniform_int(std::uint64_t n) {
  FEDRL_CHECK(n > 0);
  unsigned __int128 m = static_cast<unsigned __int128>(next_u64()) * n;
  std::uint64_t low = static_cast<std::uint64_t>(m);
  if (low < n) {
    const std::uint64_t threshold = (0 - n) % n;
    while (low < threshold) {
      m = static_cast<unsigned __int128>(next_u64()) * n;
      low = static_cast<std::uint64_t>(m);
    }
  }
  return static_cast<std::uint64_t>(m >> 64);
}

double Rng::normal() {
  // u1 in (0, 1] so log(u1) is finite.
  const double u1 = 1.0 - uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

std::size_t Rng::categorical(const double* w, std::size_t n) {
  FEDRL_CHECK(n > 0);
  double total = 0.0;
  for (std::size_t i = 0; i < n; ++i) total += w[i];
  FEDRL_CHECK(total > 0.0);
  const double u = uniform() * total;
  double acc = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    acc += w[i];
    if (u < acc) return i;
  }
  // Rounding left u at or above the final sum: return the last index with positive weight.
  for (std::size_t i = n; i-- > 0;)
    if (w[i] > 0.0) return i;
  return n - 1;
}

double Rng::exponential(double mean) { return -mean * std::log(1.0 - uniform()); }

// The expressions of normal() and exponential() at their extreme draw, u1 = 1 - uniform() = 2^-53.
double Rng::normal_max() { return std::sqrt(-2.0 * std::log(0x1.0p-53)); }
double Rng::exponential_max() { return -std::log(0x1.0p-53); }

}  // namespace fedrl
