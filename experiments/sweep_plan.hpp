// A sweep's plan (sweep.hpp says what a sweep is): the sweep file read and validated whole, its
// runs expanded lazily, one at a time.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "engine/params.hpp"
#include "scenarios/memory.hpp"
#include "scenarios/params.hpp"

namespace fedrl {

struct SweepRun {
  int index = 0;
  int config = 0;
  std::string label;  // the configuration: case label and grid values
  std::vector<std::pair<std::string, std::string>> swept;  // key -> value (TOML text)
  std::vector<std::string> overrides;                      // key=value for ParamSet
  long seed = 1;
};

// One assignment of the sweep file ([set], a [[case]] or a [grid] value) and its line.
struct SweepAssign {
  std::string key, text;  // text: the value in TOML syntax
  int line = 0;
};

// A sweep, expanded lazily: run i is configuration i / seeds.size() (case x grid point, in
// odometer order, last grid key fastest) with seed seeds[i % seeds.size()]. Nothing per run is
// held, so a sweep of any number of seeds costs the memory of one.
struct SweepPlan {
  struct Case {
    std::string label;
    std::vector<SweepAssign> sets;
  };
  std::string file;
  std::string scenario;                         // resolved path
  ParamSet scenario_params = default_params();  // the scenario file, read once
  std::vector<std::string> swept_keys;
  std::vector<long> seeds;
  int seeds_line = 0;
  std::vector<SweepAssign> base;  // [set]
  std::vector<Case> cases;        // [[case]], crossed over its axes (one empty case without)
  std::vector<std::pair<std::string, std::vector<SweepAssign>>> grid;
  std::size_t configs = 0;  // cases x grid points; configs x seeds <= kMaxSweepRuns
  // The largest memory estimate of one run over the configurations (scenarios/memory.hpp), and
  // the configuration's index; what the sweep's table of runs takes.
  MemoryEstimate run_memory;
  std::size_t run_memory_config = 0;
  MemoryEstimate table_memory;

  std::size_t size() const { return configs * seeds.size(); }
  SweepRun run(std::size_t i) const;
  // Run i's parameters: the scenario file, then the sweep's overrides, each blamed on its line.
  ParamSet params(std::size_t i) const;
};

// A sweep has at most this many runs (a run's index is an int).
constexpr std::size_t kMaxSweepRuns = 2147483647;

// Throws InputError unless the sweep's table and `jobs` runs at once fit the memory limit of the
// sweep's [set] (run.memory_limit, else the machine's), naming the sweep file and --jobs.
void check_sweep_memory(const SweepPlan& plan, int jobs);

// Parses a sweep file and validates all of it before any run: every override against the
// scenario, every configuration's whole scenario (the cross-key checks), the seeds (distinct;
// run.seed is refused in [set], [[case]] and [grid]), its size (at most kMaxSweepRuns runs) and
// the memory of its table and of each configuration's run (before either is made). Throws
// InputError naming the sweep file's line.
SweepPlan load_sweep(const std::string& path);

// Display text of a value (TOML text) for labels and CSV: strings unquoted.
std::string display_value(const std::string& toml_text);

}  // namespace fedrl
