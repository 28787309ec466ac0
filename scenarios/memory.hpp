// The memory a run or a sweep will need, estimated before it starts, and the limit it must fit
// (run.memory_limit, or the machine's memory: MemTotal in /proc/meminfo). A run or sweep whose
// estimate exceeds the limit is refused with exit 2 and the estimate, before anything is written:
// fedrl never starts what cannot finish for lack of memory (an abort, or bad_alloc, hours in).
// The estimate counts what grows with the run: the episode records (one per agent per episode,
// reserved at the start) and their episodes.csv, the events kept for run.events, the agents'
// parameters and optimiser state, the aggregator's pairwise tables, the traces; a sweep adds its
// table of runs and, per job, a run (run_memory: scenarios/scenario.hpp). Formulas: docs/inputs.md,
// "Memory".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fedrl {

class ParamSet;

struct MemoryPart {
  std::string what;  // "episode records (10000 agents x 100000 episodes x 48 bytes)"
  double bytes = 0;
  std::string key;  // the key that makes it grow (blamed when the estimate is refused)
};

struct MemoryEstimate {
  std::vector<MemoryPart> parts;
  double total() const;
  // "48.3 GiB: episode records ... 44.7 GiB, ..." (the parts above 1% of the total).
  std::string text() const;
  void add(const MemoryEstimate& e, double times = 1.0, const std::string& prefix = "");
};

// The machine's memory in bytes (MemTotal in /proc/meminfo), 0 if it cannot be read.
std::uint64_t machine_memory();
// "1.5 GiB", "312 MiB".
std::string memory_text(double bytes);

// The limit an estimate must fit: run.memory_limit if > 0, else the machine's memory (0: unknown,
// nothing is checked).
struct MemoryLimit {
  double bytes = 0;
  std::string text;  // "run.memory_limit = 1e+09 bytes (953.7 MiB)", "the machine's memory (...)"
  // "WHAT whose memory estimate fits in TEXT", for a message's "expected".
  std::string expected(const std::string& what) const;
};
MemoryLimit memory_limit(const ParamSet& p);

// Throws InputError unless `e` fits p's run.memory_limit (or, at 0, the machine's memory):
// "LOCATION: KEY: expected WHAT that fits in LIMIT (...), found an estimate of ...", blaming
// run.memory_limit if set, else the key of the largest part. `what`: "a run", "a sweep".
void check_memory(const ParamSet& p, const MemoryEstimate& e, const std::string& what);

}  // namespace fedrl
