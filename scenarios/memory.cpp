#include "scenarios/memory.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "agents/policies.hpp"
#include "engine/params.hpp"
#include "engine/trace.hpp"
#include "federation/federation.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

namespace {
// Per agent: the policy's parameters, its gradient, Adam's two moments, the server's copy of its
// latest update, its reply and the aggregation's working copies: about eight vectors of the
// parameters, and a few kB of fixed state (environment, streams, buffers).
constexpr double kParamCopies = 8;
constexpr double kAgentFixed = 4096;
// run.events keeps every traced event: a run traces about 8 per agent-episode (episode begin and
// end, send and receive both ways, its share of the rounds and cross-evaluations), each kept as a
// record and then as a line of events.csv.
constexpr double kEventsPerEpisode = 8;
constexpr double kEventLine = 40;
// episodes.csv: about 48 characters a record (outputs.cpp reserves that), intervals.csv a few more.
constexpr double kEpisodeLine = 56;
// fedrl itself: code, libraries, thread stacks, the scenario.
constexpr double kProcess = 64.0 * 1024 * 1024;
}  // namespace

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

MemoryEstimate run_memory(const Scenario& s) {
  const ParamSet& p = s.params;
  const double n = s.n_agents, episodes = s.episodes;
  const double values = static_cast<double>(make_policy(p, *s.task->make(0))->num_params());
  const bool twin = s.baseline && !s.adversaries.empty();
  const std::string grows = p.is_set("run.episodes") ? "run.episodes" : "federation.n_agents";
  MemoryEstimate e;
  e.parts.push_back({"fedrl itself", kProcess, grows});
  // The main run's records are kept while its twin runs and keeps its own.
  const double records = (twin ? 2 : 1) * n * episodes;
  e.parts.push_back({fmt::format("episode records ({:g} agents x {:g} episodes{} x {} bytes)", n,
                                 episodes, twin ? " x 2 with the twin" : "", sizeof(EpisodeRecord)),
                     records * static_cast<double>(sizeof(EpisodeRecord)), grows});
  e.parts.push_back({fmt::format("episodes.csv ({} bytes a record)", kEpisodeLine),
                     n * episodes * kEpisodeLine, grows});
  if (s.events)
    e.parts.push_back(
        {fmt::format("run.events ({} events an agent-episode x {} bytes)", kEventsPerEpisode,
                     sizeof(TraceRecord) + kEventLine),
         n * episodes * kEventsPerEpisode * (static_cast<double>(sizeof(TraceRecord)) + kEventLine),
         "run.events"});
  e.parts.push_back({fmt::format("agents ({:g} x ({:g} parameters x {:g} copies x 8 bytes + {:g} "
                                 "bytes))",
                                 n, values, kParamCopies, kAgentFixed),
                     n * (values * kParamCopies * 8 + kAgentFixed), "federation.n_agents"});
  // Krum's scores: the pairwise distances, their order and prefix sums, c x c each.
  const std::string& rule = s.federation.aggregator.name;
  if (rule == "krum" || rule == "multi_krum")
    e.parts.push_back({fmt::format("{}'s pairwise tables (4 x {:g} x {:g} x 8 bytes)", rule, n, n),
                       4 * n * n * 8, "federation.n_agents"});
  return e;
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
