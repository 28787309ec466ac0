// The tables of a sweep: each finished run's row.csv (its metric columns and the digest of its
// configuration), results.csv and aggregate.csv (per configuration and metric X: X_mean, X_std,
// X_n and X_ci95 over the seeds that gave a value), the table printed per configuration, and the
// state of a run's folder (done, missing, stale).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "experiments/results.hpp"
#include "experiments/sweep_plan.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

using Metrics = std::vector<std::pair<std::string, std::string>>;

// The column names of row.csv files, shared by every row that has them.
struct Header {
  std::vector<std::string> keys;
  std::map<std::string, std::size_t> index;
};

// A finished run's results.csv cells, kept as its CSV value line (a few hundred bytes a run).
struct Row {
  std::shared_ptr<const Header> header;  // null: not finished
  std::string cells;
  bool done() const { return header != nullptr; }
};

// One Header per distinct column list (rows of one sweep nearly always share one).
class Headers {
 public:
  std::shared_ptr<const Header> get(const std::vector<std::string>& keys);
  Row row(const Metrics& m);

 private:
  std::vector<std::shared_ptr<const Header>> pool_;
};

// done: a row.csv of this configuration; missing: none; stale: a row.csv of another
// configuration; bad: a row.csv that is not what its run wrote (a cell that is not a number
// where a number belongs, a column dropped or a value changed: its row_digest does not match).
enum class RunState { done, missing, stale, bad };

// A run's folder, relative to the sweep's output folder.
std::string run_subdir(int config, long seed);

std::string run_dir(const std::string& out, int config, long seed);

// A row.csv: its header line and one value line; its last column, row_digest, is a digest of the
// others (header and values), so that a row changed after its run is found.
std::string row_csv(const Metrics& m);

// Whether results.csv's column k is a metric aggregate.csv aggregates (a number, null or empty
// in every row).
bool aggregated_metric(const std::string& k);

// The row of a finished run from its row.csv (its row_digest checked and left out), if it holds
// `hash` (the run's configuration): done, missing (no readable file), stale (another
// configuration's row) or bad (why: "PATH:LINE:COLUMN: NAME: expected ..., found ...").
RunState read_row(const std::string& path, const std::string& hash, Headers& headers, Row& row,
                  std::string* why = nullptr);

const char* state_name(RunState s);

// Run i of the plan in out: finished for its current configuration (row filled), or not (why:
// for a bad row, its message).
RunState run_state(const SweepPlan& plan, std::size_t i, const std::string& out, Headers& headers,
                   Row& row, std::string* why = nullptr);

// results.csv and aggregate.csv in out, from the rows of the finished runs (atomically).
void write_tables(const SweepPlan& plan, const std::vector<Row>& rows, const std::string& out);

// A finished run's outputs and row.csv (its results.csv row) in dir; returns the row.
Metrics write_run(const std::string& dir, const Scenario& s, const RunResult& r);

// The per-configuration table on stdout: mean +- std of the headline metrics over the seeds, and
// n, the seeds that gave a p_sa (none where the honest twin wins nothing).
void print_table(const SweepPlan& plan, const std::vector<Row>& rows, const std::string& out);

}  // namespace fedrl
