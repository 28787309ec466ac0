// What a run gives: the metrics of one simulation of a scenario (and of its honest twin), per
// agent, of detection and timing, and its records. Filled by the runner (runner.hpp), written by
// the outputs (outputs.hpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/trace.hpp"
#include "federation/federation.hpp"

namespace fedrl {

struct AgentSummary {
  int id = 0;
  std::string role;  // "honest" or "adversary:<attack>"
  std::string environment;
  double win_ratio = 0;        // evaluation episodes of the final parameters
  double train_win_ratio = 0;  // over training episodes
  double eval_return = 0;      // mean cumulative reward of the evaluation episodes
  // The task's progress metric (Task::progress_metric; AutoNav: the mean safe flight, metres
  // flown per evaluation episode).
  std::optional<double> mean_safe_flight;
  // ComA: mean of the cross-evaluated rewards r[i] of this agent's shared policy, over the
  // pre-train phase and over the whole run (how to choose coma.r_th).
  std::optional<double> cross_eval_reward_pretrain, cross_eval_reward;
  std::uint64_t bytes_sent = 0, messages_sent = 0, bytes_received = 0;
  double mean_cycle_seconds = 0;  // simulated time between the agent's consecutive episode ends
};

// Detection (SPEC 11), from the flag decisions the server made (Federation::decisions): the
// detector's (defense.detector), or ComA's Alg. 3 when there is none. An agent's flag at time t
// is that of its last decision at or before t (not flagged before its first).
struct AdversaryDetection {
  int agent = 0;
  int attack_start_episode = 1;
  std::optional<long> attack_start_round;      // the round of its first attacking update
  std::optional<double> attack_start_seconds;  // when it sent that update
  std::optional<long> detected_round;          // the decision from which it stays flagged
  std::optional<double> detected_seconds;      // that decision's simulated time
  std::optional<double> latency_seconds;       // detected - attack start (negative: before it)
  // The median over honest agents of the episodes each ended from the attack start (its first
  // attacking update's time, inclusive) to the decision (inclusive); negative: those ended from
  // the decision to the attack start, when it came first.
  std::optional<double> latency_episodes;
  std::optional<int> latency_adversary_episodes;  // its own episodes ended by then - (start - 1)
  std::optional<long> latency_rounds;  // server rounds from the attack's to the decision's
  bool flagged_before_attack = false;  // detected before it sent an attacking update
  // Decisions about it from its attack start on, and how many of them flagged it (a detector
  // that keeps flipping, such as fedpg_br's filter, can exclude it most rounds yet never keep it
  // flagged to the end).
  long decisions_attacking = 0, decisions_attacking_flagged = 0;
};
// An honest agent's episodes, each flagged or not by its agent's flag when it ended; ComA's
// pre-train episodes (episode <= its pre-train length) apart.
struct HonestDetection {
  int agent = 0;
  long episodes = 0, episodes_flagged = 0;
  long pretrain_episodes = 0, pretrain_episodes_flagged = 0;
  bool flagged_at_end = false;
};

// A point of the learning curve (run.curve_every): agent i's policy (-1: the server's, under a
// gradient strategy) after `round` rounds, evaluated greedily (run.curve_episodes episodes in its
// own environment, the server's in agent 0's), at simulated time `time`; `trajectories`: the
// episodes per agent by then (run_metrics.hpp's accounting).
struct CurvePoint {
  int agent = 0;
  int round = 0;
  Time time = 0;
  double trajectories = 0;
  double eval_return = 0;
};

struct RunResult {
  double win_ratio = 0;    // mean over honest agents
  double eval_return = 0;  // mean over honest agents of their evaluation episodes' return
  std::optional<double> baseline_eval_return;  // the honest twin's
  std::optional<double> worst_return;          // the task's (p_sa from returns: Task)
  // The trajectories per agent (mean over honest agents) until the honest agents' mean training
  // return of one round first reaches run.target_return, and that round's simulated time.
  std::optional<double> trajectories_to_target;
  std::optional<double> seconds_to_target_return;
  std::vector<CurvePoint> curve;  // run.curve_every
  // The same from the learning curve: the first of its rounds at which the honest agents' mean
  // greedy return reaches run.target_return (FedPG-BR's measure).
  std::optional<double> curve_trajectories_to_target;
  double train_win_ratio = 0;  // mean over honest agents
  std::optional<double> baseline_win_ratio;
  // From the task's progress metric where it has one (AutoNav: MSF), else from the win ratio.
  std::optional<double> p_sa;
  // The task's progress metric (AutoNav: MSF, the mean over honest agents of the evaluation
  // episodes' metres flown before a crash or the step cap), and the same for the honest twin.
  std::string progress_metric;  // its name; empty: the task has none
  std::optional<double> mean_safe_flight, baseline_mean_safe_flight;
  // Files the task draws of the evaluation episodes (Task::sketch; AutoNav: trajectories.svg).
  std::vector<std::pair<std::string, std::string>> files;  // (name, content)
  double consensus_std = 0;   // std of the elements of the honest agents' mean final theta
  double consensus_norm = 0;  // its Euclidean norm
  // Tabular policies: the mean total-variation distance between the honest agents' final
  // policies over the visited states (analysis/metrics.hpp), and how many states that is.
  std::optional<double> policy_disagreement;
  int visited_states = 0;
  // Parameters that outgrew the doubles: the agents whose final parameters hold an inf or NaN,
  // and the first round close at which the consensus statistics (the honest mean's norm or std)
  // were not finite (they overflow first: squares of parameters past 1e154).
  std::vector<int> non_finite_agents;
  std::optional<long> consensus_overflow_round;
  std::optional<double> consensus_overflow_seconds;
  std::vector<AgentSummary> agents;
  bool detection = false;  // something flags: a detector or the strategy (the fields below)
  std::string detector;    // the detector's name, or the strategy's (ComA's Alg. 3)
  std::string response;    // "exclude" | "interval"
  bool intervals = false;  // the intervals change (the strategy's rule or the interval response)
  std::vector<AdversaryDetection> detection_adversaries;
  std::vector<HonestDetection> detection_honest;
  // False alarms per honest agent-episode (after ComA's pre-train; the pre-train's apart): the
  // same measure under sync, deadline and async rounds, in the units of the latency.
  long honest_agent_episodes = 0, honest_agent_episodes_pretrain = 0;
  int pretrain_episodes = 0;               // the strategy's pre-train length (ComA), else 0
  std::optional<double> false_alarm_rate;  // honest agent-episodes flagged / honest agent-episodes
  std::optional<double> false_alarm_rate_pretrain;  // the same over the pre-train's episodes
  int honest_flagged_at_end = 0;
  std::uint64_t decisions = 0;                  // flag decisions recorded
  std::optional<double> mean_comm_adversarial;  // mean interval (ComA: after pre-train)
  std::optional<double> mean_comm_honest;
  std::uint64_t cross_evals = 0, late_updates = 0, reply_timeouts = 0;
  std::uint64_t unevaluated = 0;  // FederationCounters::unevaluated
  // Replies the aggregator computed, and those of them that fell back to the agent's own
  // parameters (too few inputs for the rule; agents/aggregator.hpp).
  std::uint64_t aggregated_replies = 0, fallback_replies = 0;
  // Gradient strategies (fedpg, fedpg_br): the rounds (async: gradients) that moved theta, and the
  // staleness of the gradients used (such steps since the theta a gradient was computed at).
  bool gradients = false;
  std::uint64_t server_steps = 0, staleness_max = 0;
  double staleness_mean = 0;
  std::optional<double> mean_round_duration_seconds;  // first update -> replies, per round
  std::optional<double> mean_round_period_seconds;    // between consecutive round closes
  std::optional<double> time_to_target_seconds;       // training win ratio first >= run.target
  std::optional<int> episode_at_target;
  std::vector<EpisodeRecord> episodes;
  std::vector<RoundRecord> rounds;
  std::vector<ConsensusSample> consensus;  // the honest mean's norm and std at round closes
  double sim_time_seconds = 0;
  double wall_seconds = 0;
  std::uint64_t events = 0, messages = 0, bytes = 0, retransmissions = 0, lost = 0;
  // run.events: every traced event and the names of their kinds (else empty).
  std::vector<TraceRecord> event_records;
  std::vector<std::string> event_kinds;
  std::string fingerprint;         // ordered event trace and final parameters
  std::string params_fingerprint;  // final parameters only
};

}  // namespace fedrl
