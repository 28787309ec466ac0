#include "engine/trace.hpp"

#include <fmt/core.h>

namespace fedrl {

std::string Fingerprint::hex() const {
  return fmt::format("{:016x}{:016x}", mix(a_), mix(b_ ^ count_));
}

std::uint32_t TraceSink::kind(const std::string& name) {
  for (std::uint32_t i = 0; i < kinds_.size(); ++i)
    if (kinds_[i] == name) return i;
  kinds_.push_back(name);
  return static_cast<std::uint32_t>(kinds_.size() - 1);
}

}  // namespace fedrl
