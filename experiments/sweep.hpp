// Sweeps: a grid over scenario keys and seeds, expanded into runs and run in parallel. Results
// do not depend on the number of jobs. Resumable: each finished run leaves DIR/runs/cNNN/seed-S/
// with summary.json, episodes.csv and row.csv; rerunning into DIR reuses every finished run whose
// resolved configuration is unchanged. DIR/results.csv (one row per run) and DIR/aggregate.csv
// (per configuration and metric X: X_mean, X_std, X_n and X_ci95 over the seeds that gave a
// value) are rewritten atomically as runs finish (at most about once a second) and at the end, so
// a sweep killed at any moment loses no finished run and leaves no broken row.
//
// Beyond one machine: a shard (--shard I/N) runs only the runs whose index is I mod N into the
// same DIR/runs/ layout and writes no table, so N shards on machines sharing DIR (a network file
// system) never write one file at once; every file goes to a temporary name unique to its host and
// process and is renamed into place (write_file_atomic), which needs no lock. Each shard computes
// the honest twins its runs need (a twin shared with another shard's run is computed by both, with
// the same result). merge_sweep then writes results.csv and aggregate.csv byte for byte as one
// machine running the whole sweep would.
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

#include <cstddef>
#include <string>
#include <vector>

#include "experiments/sweep_plan.hpp"

namespace fedrl {

struct SweepOptions {
  int jobs = 1;
  std::string out;
  std::string out_option = "--out";  // where `out` came from, for messages
  bool quiet = false;
  // A shard (shards >= 1): only the runs whose index is shard mod shards, and no tables written.
  // shards = 0: the whole sweep.
  int shard = 0;
  int shards = 0;
};

// Whether run `index` is one of opt's selection (its shard's, or any without a shard).
bool in_selection(std::size_t index, const SweepOptions& opt);

// Runs the plan's selection; returns the number of runs executed (not reused). Throws on I/O
// errors. Each run's scenario is built when a worker takes it. Runs that need a process of their
// own (simgrid) run in worker processes (experiments/worker_client.hpp), with the same results.
// Without a shard it rewrites results.csv and aggregate.csv at most about once a second and at the
// end (each run's row.csv is written as it finishes) and prints a table per configuration (unless
// quiet); a shard writes only its runs' folders.
int run_sweep(const SweepPlan& plan, const SweepOptions& opt);

// merge_sweep's result when runs are missing (fedrl sweep --merge's exit code).
constexpr int kSweepIncomplete = 3;

// Writes opt.out's results.csv and aggregate.csv from the finished runs' row.csv files and prints
// the table (unless quiet), running nothing; returns 0. If any run of the plan is not finished
// (for its current configuration and input files), names those runs on stderr, writes nothing
// and returns kSweepIncomplete. A row.csv changed after its run (RunState::bad) throws
// InputError naming its file, line, column and value. Throws on I/O errors.
int merge_sweep(const SweepPlan& plan, const SweepOptions& opt);

// The selection's runs as TSV, a header line then one line per run in index order: run (index),
// config, seed, state (done; missing: no row.csv; stale: a row.csv of another configuration; bad:
// a row.csv changed after its run), dir (the run's folder relative to opt.out) and label. Reads
// opt.out, writes nothing.
std::string sweep_list_tsv(const SweepPlan& plan, const SweepOptions& opt);

// One run of a sweep, in this process: load_scenario(scenario, overrides), run it (and its twin if
// asked), write its outputs and row.csv into dir. What a worker process does for run_sweep.
void sweep_run_to_dir(const std::string& scenario, const std::vector<std::string>& overrides,
                      const std::string& dir);

}  // namespace fedrl
