// Sweeps: a grid over scenario keys and seeds, expanded into runs and run in parallel. Results
// do not depend on the number of jobs. Resumable: each finished run leaves DIR/runs/cNNN/seed-S/
// with summary.json, episodes.csv and row.csv; rerunning into DIR reuses every finished run whose
// resolved configuration is unchanged. DIR/results.csv (one row per run) and DIR/aggregate.csv
// (per configuration and metric X: X_mean, X_std, X_n and X_ci95 over the seeds that gave a
// value) are rewritten atomically after every finished run, so a sweep killed at any moment loses
// no finished run and leaves no broken row.
//
// Sweep file (TOML):
//   scenario = "gridworld-adaming.toml"     # relative to the sweep file
//   seeds = [1, 2, 3, 4, 5]                 # or a count: seeds = 5 means 1..5
//   [set]                                   # overrides for every run
//   "run.baseline" = true
//   [grid]                                  # every combination of these values
//   "adversary.lambda" = [1, 11]
//   [[case]]                                # optional: linked overrides, crossed with the grid
//   label = "n8-l1"
//   "federation.n_agents" = 8
// A case may name an axis (`axis = "defense"`): the cases of one axis are alternatives, the axes
// (in order of first appearance, the first varying slowest) are crossed with each other and with
// the grid; cases without one form one unnamed axis. A key may be set by one axis only. A
// configuration's label joins the labels of its cases (of axes with 2+ cases) and the grid values.
#pragma once

#include <string>
#include <vector>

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

struct SweepPlan {
  std::string file;
  std::string scenario;  // resolved path
  std::vector<std::string> swept_keys;
  std::vector<SweepRun> runs;
  int configs = 0;
};

// Parses and expands a sweep file; validates every override against the scenario (InputError).
SweepPlan load_sweep(const std::string& path);

struct SweepOptions {
  int jobs = 1;
  std::string out;
  bool quiet = false;
};

// Runs the plan; returns the number of runs executed (not reused). Throws on I/O errors. Runs that
// need a process of their own (simgrid) run in worker processes (scenarios/worker.hpp), with the
// same results.
int run_sweep(const SweepPlan& plan, const SweepOptions& opt);

// A digest of the resolved configuration (every key's value): equal for equal scenarios. A
// finished run's row.csv carries it, so a rerun reuses only runs whose configuration is unchanged.
std::string config_hash(const ParamSet& p);

// One run of a sweep, in this process: load_scenario(scenario, overrides), run it (and its twin if
// asked), write its outputs and row.csv into dir. What a worker process does for run_sweep.
void sweep_run_to_dir(const std::string& scenario, const std::vector<std::string>& overrides,
                      const std::string& dir);

}  // namespace fedrl
