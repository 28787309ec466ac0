// Detection (SPEC 11) and timing metrics of a run, computed from what the federation recorded:
// its flag decisions, episode and round records.
#pragma once

#include "experiments/results.hpp"
#include "federation/federation.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

// Detection from the server's flag decisions: when each adversary was flagged for good against
// when it sent its first attacking update, and how often honest agents were flagged at the
// server's round closes. r.episodes and r.rounds must be filled; r.intervals says whether the
// intervals change.
void compute_detection(const Scenario& s, const Federation& fed, RunResult& r);
// Round times, and the simulated time at which the honest agents' training win ratio (each over
// its last run.target_window episodes, averaged over honest agents) first reaches the target.
void compute_timing(const Scenario& s, const Federation& fed, RunResult& r);
// The trajectories per agent to run.target_return (RunResult::trajectories_to_target), and each
// curve point's trajectories, from the episode records.
void compute_returns(const Scenario& s, const Federation& fed, RunResult& r);

}  // namespace fedrl
