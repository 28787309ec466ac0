// Run outputs: DIR/summary.json (resolved config, metrics, counts, fingerprints) and
// DIR/episodes.csv (one row per agent and episode); autonav runs also DIR/trajectories.svg. Files
// are written to temporary names and renamed into place, so a reader never sees a half-written
// file.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "engine/csv.hpp"
#include "engine/files.hpp"
#include "engine/params.hpp"
#include "experiments/results.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

// The scalar metrics of a run as (column, text) pairs, in a fixed order: the columns of a
// sweep's results.csv. Absent values (no baseline) are empty strings.
std::vector<std::pair<std::string, std::string>> metric_columns(const RunResult& r);

std::string summary_json(const Scenario& s, const RunResult& r);
std::string episodes_csv(const Scenario& s, const RunResult& r);
// The honest agents' mean parameters at every round close: round, sim_time, norm, std.
std::string consensus_csv(const RunResult& r);
// ComA-FedRL: every agent's communication interval per episode (one column per agent).
std::string intervals_csv(const Scenario& s, const RunResult& r);
// run.curve_every: the learning curve (agent, round, trajectories, sim_time, eval_return).
std::string curve_csv(const RunResult& r);
// run.events: every traced event (time_ns, kind, entity, a, b).
std::string events_csv(const RunResult& r);
void write_outputs(const std::string& dir, const Scenario& s, const RunResult& r);

}  // namespace fedrl
