// The runner: one run of a scenario in passes (prepare, simulate, gather, evaluate), and its honest
// twin (runner.hpp).
#include "experiments/runner.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "agents/episode.hpp"
#include "agents/policies.hpp"
#include "analysis/metrics.hpp"
#include "engine/check.hpp"
#include "engine/simulation.hpp"
#include "experiments/run_metrics.hpp"
#include "experiments/worker_client.hpp"
#include "network/network_model.hpp"
#include "network/network_spec.hpp"

namespace fedrl {

PreparedRun::PreparedRun() = default;
PreparedRun::~PreparedRun() = default;

std::unique_ptr<PreparedRun> prepare_run(const Scenario& s) { return prepare_run(s, nullptr); }

std::unique_ptr<PreparedRun> prepare_run(const Scenario& s, std::unique_ptr<NetworkModel> net) {
  auto run = std::make_unique<PreparedRun>();
  run->sim = std::make_unique<Simulation>();
  run->sim->set_workers(s.threads);
  run->net = net ? std::move(net) : make_network(s.network, s.n_agents, s.seed);
  std::vector<AgentSetup> setups;
  for (int i = 0; i < s.n_agents; ++i) {
    AgentSetup a;
    a.env = s.task->make(i);
    a.policy = make_policy(s.params, *a.env);
    for (const auto& adv : s.adversaries) {
      if (adv.agent != i) continue;
      a.attack = make_attack(adv.attack);
      FEDRL_CHECK(a.attack != nullptr);
      a.attack_start = adv.start_episode;
      a.fake_eval = adv.fake_eval;
      a.fake_eval_reward = adv.fake_eval_reward;
      a.estimate_own = adv.estimate_own;
    }
    a.step_time = from_seconds(s.step_time[i]);
    a.update_time = from_seconds(s.update_time[i]);
    setups.push_back(std::move(a));
  }
  run->fed = std::make_unique<Federation>(*run->sim, *run->net, s.federation, std::move(setups));
  run->fed->start();
  return run;
}

namespace {
// The keys whose values add up to a run's simulated time, in the order a message names them (the
// traces first: what they give every agent is behind the keys they replace).
const std::vector<std::string> kTimeKeys = {"timing.device_trace",
                                            "network.availability_trace",
                                            "network.availability_period",
                                            "timing.step_time",
                                            "timing.update_time",
                                            "federation.aggregation_time",
                                            "federation.reply_timeout",
                                            "federation.deadline",
                                            "network.latency",
                                            "network.bandwidth",
                                            "network.jitter",
                                            "network.retransmit_timeout",
                                            "network.outages",
                                            "network.server_latency",
                                            "network.server_bandwidth",
                                            "run.episodes",
                                            "env.max_steps",
                                            "coma.eval_episodes"};

// The run's simulated time would leave the clock's range: an InputError naming the first time key
// the user set (the command line's or a sweep's before the file's), its value, and the others set.
[[noreturn]] void refuse_clock_overflow(const Scenario& s, const std::string& when) {
  const ParamSet& p = s.params;
  std::vector<std::string> set;
  for (bool from_file : {false, true})
    for (const auto& k : kTimeKeys)
      if (p.is_set(k) && (p.origin(k).file == p.file()) == from_file) set.push_back(k);
  const std::string key = set.empty() ? kTimeKeys.front() : set.front();
  std::string also;
  for (std::size_t i = 1; i < set.size(); ++i)
    also +=
        fmt::format("{}{} = {}", i == 1 ? "; also set: " : ", ", set[i], to_toml(p.value(set[i])));
  p.fail(
      key,
      fmt::format("durations whose run fits the clock's range ({} s, about 292 years)",
                  kClockMaxSeconds),
      fmt::format("{} = {}: the run passes it after {}{}", key, to_toml(p.value(key)), when, also));
}
}  // namespace

namespace {
// The learning curve (run.curve_every): each agent's policy evaluated greedily, in a clone of its
// own environment, from its own stream (seed, i, "curve"): it changes nothing in the run.
class CurveObserver {
 public:
  CurveObserver(const Scenario& s, Federation& fed) : s_(s), fed_(fed) {
    rng_.push_back(Rng::stream(s.seed, 0, "curve.server"));
    for (int i = 0; i < s.n_agents; ++i) rng_.push_back(Rng::stream(s.seed, i, "curve"));
  }
  // Agent i's policy (i = -1: the server's, evaluated in agent 0's environment).
  void point(int i, int done, const Policy& policy, Time now) {
    if (done == 0 || done % s_.curve_every != 0) return;
    auto env = fed_.environment(std::max(i, 0)).clone();
    env->set_objective(Objective::kNormal);
    double total = 0.0;
    for (int e = 0; e < s_.curve_episodes; ++e)
      total += run_episode(*env, policy, rng_[static_cast<std::size_t>(i + 1)], true,
                           s_.max_steps(), nullptr)
                   .total_reward;
    points.push_back(CurvePoint{i, done, now, 0, total / s_.curve_episodes});
  }
  std::vector<CurvePoint> points;

 private:
  const Scenario& s_;
  Federation& fed_;
  std::vector<Rng> rng_;
};

// Pass 1: the simulation, to its end.
void simulate(const Scenario& s, PreparedRun& run, const ProgressFn& progress,
              std::vector<CurvePoint>& curve) {
  Simulation& sim = *run.sim;
  Federation& fed = *run.fed;
  sim.trace().keep_records(s.events);
  std::optional<CurveObserver> observer;
  if (s.curve_every > 0) {
    observer.emplace(s, fed);
    if (fed.server_policy() != nullptr)  // a gradient strategy: the server's policy
      fed.set_server_hook([&](long rounds, const Policy& policy) {
        observer->point(-1, static_cast<int>(rounds), policy, sim.now());
      });
    else
      fed.set_begin_hook([&](int i, int done, const Policy& policy) {
        observer->point(i, done, policy, sim.now());
      });
  }
  // Progress is reported per episode (the callback looks at the wall clock), so it costs nothing
  // per simulated second: a long idle stretch is one jump of the clock.
  const double total = static_cast<double>(s.episodes) * s.n_agents;
  if (progress) fed.set_episode_hook([&](std::size_t begun) { progress(begun / total); });
  try {
    sim.run();
  } catch (const ClockOverflow&) {
    refuse_clock_overflow(s, fmt::format("{:.6g} s of simulated time, {} of {} episodes begun",
                                         to_seconds(sim.now()), fed.episodes().size(), total));
  }
  fed.set_episode_hook({});
  fed.set_begin_hook({});
  fed.set_server_hook({});
  if (!fed.finished()) {
    throw std::runtime_error(
        "the run stopped before every agent finished its episodes (an agent waits for a "
        "message that was lost: set federation.reply_timeout, or use a reliable transport)");
  }
  if (observer) {  // the final policies (the server's steps its hook saw)
    if (fed.server_policy() == nullptr)
      for (int i = 0; i < s.n_agents; ++i) observer->point(i, s.episodes, fed.policy(i), sim.now());
    curve = std::move(observer->points);
  }
}

// Pass 2: what the simulation recorded, and the metrics computed from it.
RunResult gather(const Scenario& s, PreparedRun& run, std::vector<CurvePoint> curve) {
  const Simulation& sim = *run.sim;
  Federation& fed = *run.fed;
  RunResult r;
  r.curve = std::move(curve);
  r.sim_time_seconds = to_seconds(sim.last_event_time());
  const NetworkStats& ns = run.net->stats();
  r.messages = ns.messages;
  r.bytes = ns.bytes;
  r.retransmissions = ns.retransmissions;
  r.lost = ns.lost;
  r.episodes = fed.take_episodes();
  r.rounds = fed.rounds();
  r.consensus = fed.consensus();
  r.cross_evals = fed.counters().cross_evals;
  r.late_updates = fed.counters().late_updates;
  r.unevaluated = fed.counters().unevaluated;
  r.reply_timeouts = fed.counters().reply_timeouts;
  r.aggregated_replies = fed.counters().replies;
  r.fallback_replies = fed.counters().fallback_replies;
  if (fed.server_policy() != nullptr) {
    const FederationCounters& c = fed.counters();
    r.gradients = true;
    r.server_steps = c.server_steps;
    r.staleness_max = c.staleness_max;
    r.staleness_mean = c.staleness_count > 0 ? static_cast<double>(c.staleness_sum) /
                                                   static_cast<double>(c.staleness_count)
                                             : 0.0;
  }
  r.intervals = s.strategy_sets_intervals() || (s.federation.detector.name != "none" &&
                                                s.federation.response == ResponseKind::kInterval);
  if (s.detects()) compute_detection(s, fed, r);
  compute_timing(s, fed, r);
  compute_returns(s, fed, r);
  for (const ConsensusSample& c : r.consensus)
    if (!std::isfinite(c.norm) || !std::isfinite(c.std)) {
      r.consensus_overflow_round = c.round;
      r.consensus_overflow_seconds = to_seconds(c.time);
      break;
    }
  return r;
}

// Pass 3: each agent's final parameters evaluated in its own environment, and what the honest
// ones have in common.
void evaluate(const Scenario& s, PreparedRun& run, RunResult& r) {
  Federation& fed = *run.fed;
  const NetworkStats& ns = run.net->stats();
  // Each agent's training episodes (in record order), gathered in one pass.
  struct TrainStats {
    int episodes = 0, wins = 0;
    Time first = -1, last = -1;
  };
  std::vector<TrainStats> train(static_cast<std::size_t>(s.n_agents));
  for (const auto& rec : r.episodes) {
    TrainStats& t = train[static_cast<std::size_t>(rec.agent)];
    ++t.episodes;
    t.wins += rec.win ? 1 : 0;
    if (t.first < 0) t.first = rec.sim_time;
    t.last = rec.sim_time;
  }
  r.progress_metric = s.task->progress_metric();
  r.worst_return = s.task->worst_return();
  const bool has_progress = !r.progress_metric.empty();
  const std::unique_ptr<EvaluationSketch> sketch = s.task->sketch();
  const Strategy& strategy = fed.strategy();
  std::vector<const Params*> honest;
  std::vector<double> wr, twr, msf, returns;
  for (int i = 0; i < s.n_agents; ++i) {
    AgentSummary a;
    a.id = i;
    a.role = "honest";
    for (const auto& adv : s.adversaries)
      if (adv.agent == i) a.role = "adversary:" + adv.attack.name;
    a.environment = fed.environment(i).name();
    auto env = fed.environment(i).clone();
    env->set_objective(Objective::kNormal);
    Rng rng = Rng::stream(s.seed, static_cast<std::uint64_t>(i), "eval");
    int wins = 0;
    double ret = 0.0, flown = 0.0;
    for (int e = 0; e < s.eval_episodes; ++e) {
      const EpisodeOutcome o =
          run_episode(*env, fed.policy(i), rng, s.eval_greedy, s.max_steps(), nullptr);
      wins += o.win ? 1 : 0;
      ret += o.total_reward;
      flown += o.progress;
      if (sketch) sketch->episode(i, *env, e);
    }
    if (has_progress) a.mean_safe_flight = s.eval_episodes > 0 ? flown / s.eval_episodes : 0.0;
    if (sketch) sketch->agent_done(i, a.role, a.mean_safe_flight.value_or(0.0));
    // The strategy's cross-evaluated rewards of this agent's policy: over its pre-train phase
    // (every base_comm episodes up to wait_train) and over the whole run.
    const std::vector<double>& rj = fed.eval_rewards()[static_cast<std::size_t>(i)];
    if (strategy.sets_intervals()) {
      const std::size_t pre = std::min<std::size_t>(
          rj.size(), static_cast<std::size_t>(strategy.pretrain_evaluations()));
      auto mean_of = [&](std::size_t n) {
        double t = 0.0;
        for (std::size_t q = 0; q < n; ++q) t += rj[q];
        return t / static_cast<double>(n);
      };
      if (pre > 0) a.cross_eval_reward_pretrain = mean_of(pre);
      if (!rj.empty()) a.cross_eval_reward = mean_of(rj.size());
    }
    a.win_ratio = s.eval_episodes > 0 ? static_cast<double>(wins) / s.eval_episodes : 0.0;
    a.eval_return = s.eval_episodes > 0 ? ret / s.eval_episodes : 0.0;
    const TrainStats& ts = train[static_cast<std::size_t>(i)];
    const int tw = ts.wins, tn = ts.episodes;
    if (tn > 1) a.mean_cycle_seconds = to_seconds(ts.last - ts.first) / (tn - 1);
    a.train_win_ratio = tn > 0 ? static_cast<double>(tw) / tn : 0.0;
    a.bytes_sent = ns.bytes_sent_by[i];
    a.messages_sent = ns.messages_sent_by[i];
    a.bytes_received = ns.bytes_received_by[i];
    if (!fed.is_adversary(i)) {
      honest.push_back(&fed.params(i));
      wr.push_back(a.win_ratio);
      twr.push_back(a.train_win_ratio);
      returns.push_back(a.eval_return);
      if (a.mean_safe_flight) msf.push_back(*a.mean_safe_flight);
    }
    r.agents.push_back(a);
  }
  r.win_ratio = mean(wr);
  r.eval_return = mean(returns);
  if (const Policy* server = fed.server_policy()) {  // a gradient strategy: the server's policy
    auto env = fed.environment(0).clone();
    env->set_objective(Objective::kNormal);
    Rng rng = Rng::stream(s.seed, 0, "eval.server");
    double total = 0.0;
    for (int e = 0; e < s.eval_episodes; ++e)
      total += run_episode(*env, *server, rng, s.eval_greedy, s.max_steps(), nullptr).total_reward;
    r.eval_return = s.eval_episodes > 0 ? total / s.eval_episodes : 0.0;
  }
  r.train_win_ratio = mean(twr);
  if (has_progress) r.mean_safe_flight = mean(msf);
  if (sketch) r.files.emplace_back(sketch->file_name(), sketch->render());
  const Params consensus = mean_params(honest);
  r.consensus_std = element_std(consensus);
  r.consensus_norm = consensus.norm();
  if (const auto pop = fed.policy(0).population(honest, fed.initial_params())) {
    r.policy_disagreement = pop->disagreement;
    r.visited_states = pop->visited_states;
  }
  for (int i = 0; i < s.n_agents; ++i)
    if (!fed.params(i).allFinite()) r.non_finite_agents.push_back(i);
}

// Pass 4: the fingerprints (of the final parameters; of the event trace and them) and the trace.
void seal(const Scenario& s, PreparedRun& run, RunResult& r) {
  Federation& fed = *run.fed;
  Fingerprint pf;
  for (int i = 0; i < s.n_agents; ++i) {
    const Params& p = fed.params(i);
    pf.add_u64(static_cast<std::uint64_t>(p.size()));
    for (Eigen::Index j = 0; j < p.size(); ++j) pf.add_double(p[j]);
  }
  r.params_fingerprint = pf.hex();
  TraceSink& trace = run.sim->trace();
  r.events = run.sim->events_executed();
  if (s.events) {
    r.event_records = trace.take_records();
    r.event_kinds = trace.kinds();
  }
  Fingerprint& tf = trace.fingerprint();
  tf.add_string(r.params_fingerprint);
  r.fingerprint = tf.hex();
}
}  // namespace

RunResult run_once(const Scenario& s, const ProgressFn& progress, const ObserveFn& observe) {
  const auto wall0 = std::chrono::steady_clock::now();
  auto run = prepare_run(s);
  if (observe) observe(*run->fed);
  std::vector<CurvePoint> curve;
  simulate(s, *run, progress, curve);
  RunResult r = gather(s, *run, std::move(curve));
  evaluate(s, *run, r);
  seal(s, *run, r);
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

void apply_baseline(RunResult& r, const RunResult& twin) {
  r.baseline_win_ratio = twin.win_ratio;
  r.baseline_eval_return = twin.eval_return;
  r.p_sa = probability_successful_attack(r.win_ratio, twin.win_ratio);
  if (r.worst_return)
    r.p_sa = probability_successful_attack(r.eval_return - *r.worst_return,
                                           twin.eval_return - *r.worst_return);
  if (r.mean_safe_flight && twin.mean_safe_flight) {
    r.baseline_mean_safe_flight = twin.mean_safe_flight;
    r.p_sa = probability_successful_attack(*r.mean_safe_flight, *twin.mean_safe_flight);
  }
}

RunResult run_scenario(const Scenario& s, const ProgressFn& progress,
                       const TwinRunner& twin_runner) {
  const bool twin = s.baseline && !s.adversaries.empty();
  ProgressFn first, second;
  if (progress) {
    first = [&](double f) { progress(twin ? 0.5 * f : f); };
    second = [&](double f) { progress(0.5 + 0.5 * f); };
  }
  RunResult r = run_once(s, first);
  if (twin) {
    // A simgrid twin would be a second SimGrid engine in this process: it runs in a worker.
    const RunResult b = twin_runner            ? twin_runner(s.honest_twin())
                        : needs_own_process(s) ? run_twin_in_worker(s)
                                               : run_once(s.honest_twin(), second);
    apply_baseline(r, b);
    r.wall_seconds += b.wall_seconds;
  }
  return r;
}

}  // namespace fedrl
