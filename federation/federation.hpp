// MT-FedRL on the engine: the event flow. Clients run episodes as timed events and exchange
// parameters with the server through a NetworkModel; the server's decisions are components:
//  - the strategy (strategies/, `federation.strategy`) says who communicates in round k, which
//    rounds aggregate and cross-evaluate, and how evaluation reports change the intervals;
//  - the aggregator (aggregators/, `defense.aggregator`) computes the replies from a round's
//    inputs: theta_i^+ = alpha theta_i^- + (1 - alpha) R_i;
//  - the detector (detectors/, `defense.detector`, optional) sees each closed round (and each
//    async or late answer, each completed cross-evaluation) before it is aggregated and flags or
//    clears agents; `exclude` keeps a flagged agent's update out of every aggregate (it still gets
//    a reply: its own parameters mixed with the others'), `interval` raises its interval.
// Every flag decision (of the detector, or of ComA's Alg. 3 when there is none) is recorded with
// the simulated time of the event that made it (decisions()).
// Round semantics:
//  - sync: the server waits for every update a round expects (the network changes only time);
//  - deadline: a round closes when all expected updates arrived or `deadline` after its first
//    one; a late update is answered at once by the aggregator over the late agent's parameters
//    and that round's participants (m = participants + 1) and influences no one else;
//  - async: each update is answered at once by the aggregator over the agent's update and the
//    latest parameters the server holds from the others that communicate in that round (k %
//    interval == 0: an agent with a long interval weighs in only every interval rounds, as under
//    sync; the strategy's stale option mixes in every agent's).
// Cross-evaluation rounds are barriers in every mode: the server waits for all n, or, with a
// barrier timeout (FederationConfig::barrier_timeout), closes the round that long after its first
// update with the updates that arrived, cross-evaluates those (each by another of them), and
// decides with the reports that arrived that long after the longest an evaluation can take
// (coma.eval_episodes x max_steps x the slowest step_time) from its requests; a policy whose
// report was lost is not judged on it.
// Availability (FederationConfig::availability): an offline agent neither trains nor sends; its
// messages wait in the network as during an outage, so the modes treat it as an outage (sync
// and cross-evaluation barriers wait for it unless a barrier timeout closes them, deadline
// rounds close without it, async goes on).
// A missing update is never aggregated as zeros: only received parameters enter an aggregate.
// Omniscient adversaries (adversary.knowledge = "omniscient"): the adversary's message leaves at
// its episode end like any update (same simulated size); its content is computed when the server
// uses it, from the honest updates it then sees: those of the round when the round stops taking
// updates (or, for a late update, of the round it missed), under async the latest honest
// parameters the server holds.
// The files, one job each: protocol.hpp (the messages), messaging.cpp (sending them, dispatching
// deliveries), client.cpp (an agent: episodes, updates, evaluations, replies), server.cpp (the
// rounds: opening, closing, late and async answers, cross-evaluation barriers), response.{hpp,cpp}
// (the flag decisions and the detector's response), federation.cpp (construction, the scheduling
// rule, accessors).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agents/learner.hpp"
#include "agents/policy.hpp"
#include "engine/rng.hpp"
#include "engine/simulation.hpp"
#include "engine/time.hpp"
#include "envs/environment.hpp"
#include "federation/aggregation.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "federation/attacks/attack.hpp"
#include "federation/detectors/detector.hpp"
#include "federation/response.hpp"
#include "federation/server_policy.hpp"
#include "federation/strategies/coma_rules.hpp"
#include "federation/strategies/strategy.hpp"
#include "network/availability.hpp"

namespace fedrl {

class NetworkModel;
struct Message;
struct MessageBody;

// How the server closes rounds (federation.rounds).
enum class RoundMode { kSync, kDeadline, kAsync };

struct FederationConfig {
  std::uint64_t seed = 1;
  int episodes = 1000;
  int max_steps = 100;      // per episode
  StrategyConfig strategy;  // its name in strategy_registry(), and ComA's keys
  RoundMode rounds = RoundMode::kSync;
  std::string alpha_schedule = "linear";
  double alpha_t = 100;    // rounds until alpha reaches its floor
  double alpha_min = 0.0;  // floor of alpha (at least 1/m)
  Time aggregation_time = 0;
  Time deadline = 0;         // deadline rounds: time from a round's first update to its close
  Time reply_timeout = 0;    // an agent waiting longer for a reply goes on alone (0: forever)
  Time barrier_timeout = 0;  // cross-evaluation barriers close this long after they open (0: never)
  // With barrier_timeout 0: close each barrier when what it waits for can no longer arrive (the
  // network's worst delivery after the longest the agents can take), the lossy transport's rule.
  bool barrier_derived = false;
  Time server_step_time = 0;  // gradient strategies: the server's time per environment step
  int eval_every = 0;         // also cross-evaluate every eval_every-th full round (0: strategy's)
  std::uint64_t header_bytes = 64;
  std::uint64_t bytes_per_value = 4;
  LearnerConfig learner;
  AggregatorConfig aggregator;
  DetectorConfig detector;  // name "none": no detector
  ResponseKind response = ResponseKind::kExclude;
  // When agents are offline (network.availability_trace): an offline agent begins no episode,
  // and its episodes and cross-evaluations in progress pause until it is back online.
  Availability availability;
  const ComaConfig& coma() const { return strategy.coma; }
};

struct AgentSetup {
  std::unique_ptr<Environment> env;
  std::unique_ptr<Policy> policy;  // holds the initial parameters
  std::unique_ptr<Attack> attack;  // null: honest
  int attack_start = 1;            // first episode at which the adversary attacks
  bool fake_eval = true;           // attacking, it reports fake_eval_reward when evaluating
  double fake_eval_reward = -1.0;
  // Before its first exchange the attack estimates the honest mean by the adversary's own
  // parameters, trained honestly meanwhile if the attack does not train (adversary.before_exchange
  // = "own"); false: nothing to recover, it shares the initial parameters (SPEC 3).
  bool estimate_own = false;
  Time step_time = 0;    // per environment step
  Time update_time = 0;  // per local training update
};

struct EpisodeRecord {
  int episode;
  int agent;
  double total_reward;
  int steps;
  bool win;
  double progress;
  Time sim_time;  // when the episode (and its update) ended
  int interval;   // the agent's communication interval at that episode's end
  // Episodes in it: the learner's batch (learner.batch: its mean return and total steps), else 1.
  int trajectories = 1;
};

struct RoundRecord {
  long round;
  int m;
  double alpha;
  Time opened;  // first update received (deadline: the first that can enter the aggregate)
  Time closed;  // aggregation done, replies sent
  bool cross_eval;
  long server_trajectories = 0;  // gradient strategies: episodes the server sampled in the round
};

// The honest agents' mean parameters (the consensus) when a round closes.
struct ConsensusSample {
  long round;
  Time time;
  double norm;  // Euclidean norm of the mean
  double std;   // standard deviation of its elements
};

struct FederationCounters {
  std::uint64_t late_updates = 0;    // deadline: updates that missed their round
  std::uint64_t reply_timeouts = 0;  // agents that stopped waiting for a reply
  std::uint64_t cross_evals = 0;     // cross-evaluation rounds
  // Of the agents a cross-evaluation round expected: how many were not evaluated in it (their
  // update or the report on it did not arrive before the barrier closed), and so not decided on.
  std::uint64_t unevaluated = 0;
  std::uint64_t replies = 0;           // theta^+ computed by the aggregator
  std::uint64_t fallback_replies = 0;  // of them: too few inputs for the rule (own parameters)
  // Gradient strategies: the server's optimizer steps, and each gradient's staleness when it was
  // used (the server's steps since the theta it was computed at was sent): sum, count, largest.
  std::uint64_t server_steps = 0;
  std::uint64_t staleness_sum = 0, staleness_count = 0, staleness_max = 0;
};

// One aggregation as the server carries it out, for observers (tests). kExcluded: the reply to
// an agent the detector keeps out of the round's aggregate (its own update with the others').
enum class AggregationKind { kRound, kLate, kAsync, kExcluded };
struct AggregationView {
  AggregationKind kind;
  long round;
  const AggInputs& inputs;            // what entered (agent ids and theta^-)
  const std::vector<Reply>& replies;  // what the server replies (to participants only)
};

class Federation {
 public:
  Federation(Simulation& sim, NetworkModel& net, FederationConfig cfg,
             std::vector<AgentSetup> agents);
  ~Federation();
  Federation(const Federation&) = delete;
  Federation& operator=(const Federation&) = delete;

  // Schedules every agent's first episode at the current time; then run the Simulation.
  void start();
  // True when every agent has finished all its episodes.
  bool finished() const;

  int num_agents() const { return static_cast<int>(agents_.size()); }
  bool is_adversary(int i) const;
  int attack_start(int i) const;
  const Policy& policy(int i) const;
  Environment& environment(int i);
  const std::vector<EpisodeRecord>& episodes() const { return records_; }
  // Moves the episode records out (episodes() is empty afterwards): a run's result keeps them
  // without a second copy.
  std::vector<EpisodeRecord> take_episodes() { return std::move(records_); }
  const std::vector<RoundRecord>& rounds() const { return round_log_; }
  const FederationConfig& config() const { return cfg_; }
  const FederationCounters& counters() const { return counters_; }
  const std::vector<ConsensusSample>& consensus() const { return consensus_; }
  // The parameters every agent started from.
  const Params& initial_params() const { return initial_; }
  // Gradient strategies (Strategy::gradients): the server's policy; null otherwise.
  const Policy* server_policy() const { return server_ ? server_->policy.get() : nullptr; }
  // Parameters agent i holds now (honest: its last theta^+, or its own after local episodes).
  const Params& params(int i) const { return policy(i).params(); }
  // The server's current communication intervals and cross-evaluated rewards.
  const std::vector<int>& comm_intervals() const { return comm_; }
  const std::vector<std::vector<double>>& eval_rewards() const { return rewards_; }
  const Strategy& strategy() const { return *strategy_; }
  const Aggregator& aggregator() const { return *aggregator_; }
  const Detector* detector() const { return detector_.get(); }  // null: none
  // Every flag decision so far, in the order made; and agent i's current flag.
  const std::vector<DetectionDecision>& decisions() const { return response_.decisions(); }
  bool flagged(int i) const { return response_.flagged(i); }
  // When agent i sent its first attacking update, and in which round (nullopt: never).
  std::optional<Time> attack_sent(int i) const;
  long attack_round(int i) const;
  // Called after every finished episode (for progress reports); may be empty.
  void set_episode_hook(std::function<void(std::size_t)> f) { episode_hook_ = std::move(f); }
  // Called when agent i begins an episode, with the episodes it has done and the policy it begins
  // with (for observers measuring the policies over training); may be empty. It must not change
  // the simulation.
  using BeginHook = std::function<void(int agent, int done, const Policy& policy)>;
  void set_begin_hook(BeginHook f) { begin_hook_ = std::move(f); }
  // Gradient strategies: called after each round's server step with the rounds done and the
  // server's policy; may be empty. It must not change the simulation.
  using ServerHook = std::function<void(long rounds, const Policy& policy)>;
  void set_server_hook(ServerHook f) { server_hook_ = std::move(f); }
  // Called at every aggregation; may be empty.
  void set_aggregation_hook(std::function<void(const AggregationView&)> f) {
    aggregation_hook_ = std::move(f);
  }

 private:
  struct Agent;
  struct Round;
  using Body = std::shared_ptr<const MessageBody>;

  // The scheduling rule (Simulation::defer): every event of the federation but an episode's
  // beginning and a reply's delivery may read what deferred episodes change, so it completes
  // them before it runs. Every such event is scheduled through at() or after().
  EventId at(Time t, Simulation::Handler h);
  EventId after(Time delay, Simulation::Handler h);

  // The client (client.cpp).
  void begin_episode(int i);
  // What agent a's attack knows (under a gradient strategy: its gradient estimate, SPEC 12).
  AttackInput attack_input(Agent& a, const HonestView* honest);
  void end_episode(int i);
  void next_or_finish(int i);
  bool attacking(const Agent& a) const;
  void on_eval_request(int i, const Message& m);
  void on_reply(int i, const Message& m);

  // The protocol (protocol.cpp).
  void send(int src, int dst, int kind, long round, Body body);
  // A message's simulated size: `values` (protocol.hpp's wire_values) and the header.
  std::uint64_t wire_bytes(std::uint64_t values) const;
  void on_message(const Message& m);

  // The server (server.cpp).
  std::vector<int> expected(long k) const;
  // Whether every agent communicates in round k (cached per round until the intervals change).
  bool all_expected(long k);
  void on_update(const Message& m);
  // Agent i's update of round k says its previous one was of round `previous`: the rounds in
  // between that expect it stop waiting for it.
  void skipped(int i, long previous, long k);
  void on_eval_result(const Message& m);
  void stop_taking(long k);  // the round takes no more updates: its aggregation is scheduled
  void close_round(long k);
  void evaluate(long k);  // sends round k's cross-evaluation requests
  // The derived barrier (FederationConfig::barrier_derived): the latest date at which an update of
  // round k from an agent of `waiting` can still arrive, and a report from an evaluator of
  // `evaluators` asked now.
  Time update_barrier_end(long k, const std::vector<int>& waiting) const;
  Time eval_barrier_end(const std::vector<int>& evaluators) const;
  void complete_evaluation(long k);  // every report arrived, or the barrier timed out
  // The detector sees `view` (fresh: the agents whose update is new in it) and decides.
  void detect_updates(long k, const AggInputs& view, const std::vector<int>& fresh);
  // Records the flags of `agents` decided in round k and carries out the response.
  void decide(long k, const std::vector<int>& agents);
  void finish_round(long k);
  void answer_async(int i, long k, Body p);
  void answer_late(int i, Round& r, Body p);
  void reply(int i, long k, std::optional<Params> theta, const SmoothingWeights& w);
  // Gradient strategies (gradient_rounds.cpp): a closed round's server step (its replies pending,
  // the round finished when the server's own work is done); an async or late answer.
  void gradient_round(long k, Round& r, const AggInputs& inputs);
  void gradient_answer(int i, long k, const Body& p, bool step);
  // Records a gradient's staleness: the server's steps since agent i received the theta it was
  // computed at.
  void note_staleness(int i);
  // An omniscient adversary's update with its content computed from the honest updates `honest`
  // (agent order); any other update unchanged.
  Body fill(int i, Body p, const std::vector<const Params*>& honest);
  // The honest updates among a round's (agent order).
  std::vector<const Params*> honest_updates(const std::map<int, Body>& got) const;
  void note(AggregationKind kind, long k, const AggInputs& inputs, const std::vector<Reply>& out);
  // The schedule's weights for round k over m agents (FederationConfig's alpha keys).
  SmoothingWeights weights(long k, std::size_t m) const;
  void sample_consensus(long k);

  Simulation& sim_;
  NetworkModel& net_;
  FederationConfig cfg_;
  std::unique_ptr<Strategy> strategy_;
  std::unique_ptr<Aggregator> aggregator_;
  std::unique_ptr<Detector> detector_;
  Response response_;
  std::vector<std::unique_ptr<Agent>> agents_;
  std::map<long, Round> rounds_;
  std::vector<Body> latest_;                  // the server's latest theta^- per agent
  std::vector<Time> arrived_at_;              // per agent: when its latest update arrived
  std::vector<long> arrived_round_;           // and of which round (0: none yet)
  std::vector<int> told_max_;                 // per agent: the largest interval it was told
  std::vector<bool> held_;                    // per round: it was held (opened) at the server
  std::vector<int> comm_;                     // the server's intervals
  std::map<long, bool> all_expected_;         // all_expected(k), for these intervals
  std::vector<std::vector<double>> rewards_;  // r[j]: cross-evaluated rewards
  std::vector<EpisodeRecord> records_;
  std::vector<RoundRecord> round_log_;
  std::vector<ConsensusSample> consensus_;
  FederationCounters counters_;
  Params initial_;
  Rng rng_server_;
  std::function<void(std::size_t)> episode_hook_;
  BeginHook begin_hook_;
  ServerHook server_hook_;
  std::unique_ptr<ServerPolicy> server_;  // gradient strategies
  std::uint64_t async_gradients_ = 0;     // their gradients answered one by one (async rounds)
  Params zeros_;                          // gradient strategies: what an attack takes as initial
  std::function<void(const AggregationView&)> aggregation_hook_;
  std::uint32_t k_begin_, k_end_, k_send_, k_recv_, k_round_, k_eval_, k_lost_, k_timeout_;
};

}  // namespace fedrl
