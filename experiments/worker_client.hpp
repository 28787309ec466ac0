// The worker client: runs that need a process of their own. SimGrid's engine is a process-wide
// singleton that cannot be re-created (network/README.md), so every simgrid run of a sweep, and the
// honest twin of a simgrid run, runs in a worker process: this fedrl executable again (posix_spawn
// + exec, never a bare fork of a multi-threaded process), as `fedrl worker` (cli/worker.cpp), which
// reads its request on standard input. A worker rebuilds its scenario from the scenario file and
// the same overrides, so it runs exactly what the caller would have.
#pragma once

#include <string>
#include <vector>

#include "experiments/results.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

// True if a run of `s` cannot share its process with another run of it (a simgrid network).
bool needs_own_process(const Scenario& s);

// The honest twin of `s` (s.honest_twin()) run in a worker process: returns the fields of its
// RunResult that a baseline uses (win_ratio, mean_safe_flight, wall_seconds).
RunResult run_twin_in_worker(const Scenario& s);

// Sweep run: load_scenario(scenario, overrides), run it (with its twin if asked) and write its
// outputs and row.csv into dir (sweep_run_to_dir), in a worker process.
void run_sweep_run_in_worker(const std::string& scenario, const std::vector<std::string>& overrides,
                             const std::string& dir);

}  // namespace fedrl
