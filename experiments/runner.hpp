// Runs a Scenario: builds the environments, policies, attacks, network and federation on a
// fresh Simulation, runs it to the end, evaluates the final parameters and gathers the metrics.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "experiments/results.hpp"
#include "federation/federation.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

class Simulation;
class NetworkModel;

// A scenario wired up and ready to run: the simulation, network and federation.
struct PreparedRun {
  PreparedRun();
  ~PreparedRun();
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<NetworkModel> net;
  std::unique_ptr<Federation> fed;
};
// Builds everything for one run; the federation is started (its first events are queued).
std::unique_ptr<PreparedRun> prepare_run(const Scenario& s);
// The same on a network of the caller's in place of the scenario's (tests script deliveries).
std::unique_ptr<PreparedRun> prepare_run(const Scenario& s, std::unique_ptr<NetworkModel> net);

// Progress: fraction of training episodes done, in [0, 1].
using ProgressFn = std::function<void(double)>;

// Called with the federation before it runs (e.g. to set an aggregation hook).
using ObserveFn = std::function<void(Federation&)>;
// Runs one simulation of the scenario (adversaries as configured).
RunResult run_once(const Scenario& s, const ProgressFn& progress = {},
                   const ObserveFn& observe = {});
// Runs the honest twin of a scenario (a sweep passes one that caches twins shared by runs).
using TwinRunner = std::function<RunResult(const Scenario& twin)>;
// Runs the scenario and, if s.baseline and there are adversaries, its honest twin; fills
// baseline_win_ratio and p_sa = 1 - WR_adv / WR_no-adv (a task with a progress metric:
// baseline_mean_safe_flight and p_sa = 1 - MSF_adv / MSF_no-adv).
RunResult run_scenario(const Scenario& s, const ProgressFn& progress = {},
                       const TwinRunner& twin_runner = {});
// Fills r's baseline fields (and p_sa) from the twin's result.
void apply_baseline(RunResult& r, const RunResult& twin);

}  // namespace fedrl
