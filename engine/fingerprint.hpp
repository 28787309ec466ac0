// A 128-bit running digest (two independent 64-bit lanes with a strong mix) for run
// fingerprints. Not cryptographic: it detects any change in an ordered stream of values.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace fedrl {

// The fingerprint epoch: which arithmetic produced a run's fingerprints. Fingerprints of one epoch
// compare; a change that moves every result on purpose (the elementary functions, say) starts the
// next one (docs/determinism.md). Epoch 1: exp, log, sin, cos, tan and tanh from the platform's C
// library (fmod and the roundings are fedrl's own, exactly as C's).
inline constexpr int kFingerprintEpoch = 1;

class Fingerprint {
 public:
  void add_u64(std::uint64_t v) {
    a_ = mix(a_ ^ v) + 0x9E3779B97F4A7C15ull;
    b_ = mix(b_ + v * 0xD6E8FEB86659FD93ull) ^ (a_ >> 29);
    ++count_;
  }
  void add_i64(std::int64_t v) { add_u64(static_cast<std::uint64_t>(v)); }
  // Exact bit pattern; +0.0 and -0.0 differ, as they may in later arithmetic.
  void add_double(double d) {
    std::uint64_t bits;
    std::memcpy(&bits, &d, sizeof bits);
    add_u64(bits);
  }
  void add_string(std::string_view s) {
    add_u64(s.size());
    for (unsigned char c : s) add_u64(c);
  }
  std::uint64_t count() const { return count_; }
  // 32 lowercase hex digits.
  std::string hex() const;

  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t a_ = 0x243F6A8885A308D3ull;
  std::uint64_t b_ = 0x13198A2E03707344ull;
  std::uint64_t count_ = 0;
};

}  // namespace fedrl
