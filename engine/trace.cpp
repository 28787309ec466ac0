#include "engine/trace.hpp"

#include <cstdio>

namespace fedrl {

std::string Fingerprint::hex() const {
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(mix(a_)),
                static_cast<unsigned long long>(mix(b_ ^ count_)));
  return buf;
}

std::uint32_t TraceSink::kind(const std::string& name) {
  for (std::uint32_t i = 0; i < kinds_.size(); ++i)
    if (kinds_[i] == name) return i;
  kinds_.push_back(name);
  return static_cast<std::uint32_t>(kinds_.size() - 1);
}

}  // namespace fedrl
