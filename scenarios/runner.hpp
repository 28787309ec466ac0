// Runs a Scenario: builds the environments, policies, attacks, network and federation on a
// fresh Simulation, runs it to the end, evaluates the final parameters and gathers the metrics.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agents/federation.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

struct AgentSummary {
  int id = 0;
  std::string role;  // "honest" or "adversary:<attack>"
  std::string environment;
  double win_ratio = 0;                    // evaluation episodes of the final parameters
  double train_win_ratio = 0;              // over training episodes
  double eval_return = 0;                  // mean cumulative reward of the evaluation episodes
  std::optional<double> mean_safe_flight;  // autonav: mean metres flown per evaluation episode
  std::uint64_t bytes_sent = 0, messages_sent = 0, bytes_received = 0;
};

struct RunResult {
  double win_ratio = 0;        // mean over honest agents
  double train_win_ratio = 0;  // mean over honest agents
  std::optional<double> baseline_win_ratio;
  std::optional<double> p_sa;  // from MSF for autonav, from the win ratio otherwise
  // autonav: MSF, the mean over honest agents of the evaluation episodes' metres flown
  // before a crash (or the step cap); and the same for the honest twin.
  std::optional<double> mean_safe_flight, baseline_mean_safe_flight;
  std::string trajectories_svg;  // autonav: the evaluation paths drawn on the floor plans
  double consensus_std = 0;      // std of the elements of the honest agents' mean final theta
  double consensus_norm = 0;     // its Euclidean norm
  std::vector<AgentSummary> agents;
  std::vector<EpisodeRecord> episodes;
  std::vector<RoundRecord> rounds;
  double sim_time_seconds = 0;
  double wall_seconds = 0;
  std::uint64_t events = 0, messages = 0, bytes = 0, retransmissions = 0, lost = 0;
  std::string fingerprint;         // ordered event trace and final parameters
  std::string params_fingerprint;  // final parameters only
};

// Progress: fraction of training episodes done, in [0, 1].
using ProgressFn = std::function<void(double)>;

// Runs one simulation of the scenario (adversaries as configured).
RunResult run_once(const Scenario& s, const ProgressFn& progress = {});
// Runs the scenario and, if s.baseline and there are adversaries, its honest twin; fills
// baseline_win_ratio and p_sa = 1 - WR_adv / WR_no-adv (autonav: baseline_mean_safe_flight
// and p_sa = 1 - MSF_adv / MSF_no-adv).
RunResult run_scenario(const Scenario& s, const ProgressFn& progress = {});

}  // namespace fedrl
