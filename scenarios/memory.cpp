#include "scenarios/memory.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "engine/params.hpp"

namespace fedrl {

double MemoryEstimate::total() const {
  double t = 0;
  for (const auto& p : parts) t += p.bytes;
  return t;
}

std::string memory_text(double bytes) {
  const char* units[] = {"bytes", "kiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024 && u < 6) {
    bytes /= 1024;
    ++u;
  }
  return u == 0 ? fmt::format("{:.0f} bytes", bytes) : fmt::format("{:.1f} {}", bytes, units[u]);
}

std::string MemoryEstimate::text() const {
  const double t = total();
  std::vector<const MemoryPart*> big;
  for (const auto& p : parts)
    if (p.bytes >= 0.01 * t) big.push_back(&p);
  std::stable_sort(big.begin(), big.end(),
                   [](const MemoryPart* a, const MemoryPart* b) { return a->bytes > b->bytes; });
  std::string o = memory_text(t) + ":";
  for (std::size_t i = 0; i < big.size(); ++i)
    o += fmt::format("{} {} {}", i ? "," : "", big[i]->what, memory_text(big[i]->bytes));
  return o;
}

void MemoryEstimate::add(const MemoryEstimate& e, double times, const std::string& prefix) {
  for (const auto& p : e.parts) parts.push_back({prefix + p.what, times * p.bytes, p.key});
}

std::uint64_t machine_memory() {
  std::FILE* f = std::fopen("/proc/meminfo", "r");
  if (f == nullptr) return 0;
  char line[256];
  unsigned long long kb = 0;
  while (std::fgets(line, sizeof line, f) != nullptr)
    if (std::sscanf(line, "MemTotal: %llu kB", &kb) == 1) break;
  std::fclose(f);
  return kb * 1024;
}

MemoryLimit memory_limit(const ParamSet& p) {
  MemoryLimit m;
  const double set = p.get_double("run.memory_limit");
  if (set > 0) {
    m.bytes = set;
    m.text = fmt::format("run.memory_limit = {:g} bytes ({})", set, memory_text(set));
  } else {
    m.bytes = static_cast<double>(machine_memory());
    m.text =
        fmt::format("the machine's memory ({}, MemTotal in /proc/meminfo)", memory_text(m.bytes));
  }
  return m;
}

std::string MemoryLimit::expected(const std::string& what) const {
  return fmt::format("{} whose memory estimate fits in {}", what, text);
}

void check_memory(const ParamSet& p, const MemoryEstimate& e, const std::string& what) {
  const MemoryLimit m = memory_limit(p);
  if (m.bytes <= 0 || e.total() <= m.bytes) return;
  const MemoryPart* worst = &e.parts.front();
  for (const auto& part : e.parts)
    if (part.bytes > worst->bytes) worst = &part;
  const std::string key = p.is_set("run.memory_limit") ? "run.memory_limit" : worst->key;
  p.fail(key, m.expected(what), "an estimate of " + e.text());
}

}  // namespace fedrl
