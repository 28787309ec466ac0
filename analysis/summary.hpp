// Run outputs: DIR/summary.json (resolved config, metrics, counts, fingerprints) and
// DIR/episodes.csv (one row per agent and episode); autonav runs also DIR/trajectories.svg. Files
// are written to temporary names and renamed into place, so a reader never sees a half-written
// file.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "scenarios/params.hpp"
#include "scenarios/runner.hpp"

namespace fedrl {

// A number in a CSV cell: the shortest decimal that reads back to the same double, "null" if
// not finite (as summary.json writes it).
std::string csv_number(double d);

// The scalar metrics of a run as (column, text) pairs, in a fixed order: the columns of a
// sweep's results.csv. Absent values (no baseline) are empty strings.
std::vector<std::pair<std::string, std::string>> metric_columns(const RunResult& r);

// The resolved parameters as a JSON object nested by section.
std::string config_json(const ParamSet& p);
std::string summary_json(const Scenario& s, const RunResult& r);
std::string episodes_csv(const Scenario& s, const RunResult& r);
// The honest agents' mean parameters at every round close: round, sim_time, norm, std.
std::string consensus_csv(const RunResult& r);
// ComA-FedRL: every agent's communication interval per episode (one column per agent).
std::string intervals_csv(const Scenario& s, const RunResult& r);
// Writes `content` to `path` atomically: to a temporary name unique to this host, process and call
// (PATH.tmp-HOST-PID-N), then renamed into place; safe when several processes, on one machine or
// several sharing a network file system, write into one folder. A killed writer may leave its
// temporary file behind (never PATH itself half-written). Throws std::runtime_error.
void write_file_atomic(const std::string& path, const std::string& content);
void write_outputs(const std::string& dir, const Scenario& s, const RunResult& r);

}  // namespace fedrl
