#include "scenarios/runner.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <set>
#include <stdexcept>

#include "agents/episode.hpp"
#include "analysis/metrics.hpp"
#include "engine/check.hpp"
#include "engine/simulation.hpp"
#include "network/network_model.hpp"
#include "network/network_spec.hpp"
#include "scenarios/autonav/autonav.hpp"
#include "scenarios/autonav/trajectory_svg.hpp"
#include "scenarios/environments.hpp"
#include "scenarios/worker.hpp"

namespace fedrl {
namespace {
constexpr int kSvgPathsPerAgent = 4;  // evaluation paths drawn per agent in trajectories.svg
}  // namespace

namespace {
// Detection (SPEC 11) from the server's flag decisions: when each adversary was flagged for good
// against when it sent its first attacking update, and how often honest agents were flagged at
// the server's round closes.
void compute_detection(const Scenario& s, const Federation& fed, RunResult& r) {
  r.detection = true;
  r.detector = s.detector.name != "none" ? s.detector.name : "coma";
  r.response = s.detector.name != "none" ? s.response : "interval";
  const int n = s.n_agents;
  const auto& decisions = fed.decisions();
  r.decisions = decisions.size();
  std::vector<std::vector<const DetectionDecision*>> by_agent(static_cast<std::size_t>(n));
  for (const auto& d : decisions) by_agent[static_cast<std::size_t>(d.agent)].push_back(&d);
  std::vector<std::vector<Time>> ended(static_cast<std::size_t>(n));  // episode end times
  for (const auto& e : r.episodes) ended[static_cast<std::size_t>(e.agent)].push_back(e.sim_time);
  std::set<long> rounds;  // the rounds the server held
  std::vector<Time> closes;
  for (const auto& rr : r.rounds) {
    rounds.insert(rr.round);
    closes.push_back(rr.closed);
  }
  std::sort(closes.begin(), closes.end());
  auto rounds_in = [&](long lo, long hi) {  // server rounds k with lo <= k <= hi
    return hi < lo
               ? 0L
               : static_cast<long>(std::distance(rounds.lower_bound(lo), rounds.upper_bound(hi)));
  };
  long flagged_rounds = 0;
  for (int i = 0; i < n; ++i) {
    const auto& ds = by_agent[static_cast<std::size_t>(i)];
    if (fed.is_adversary(i)) {
      AdversaryDetection d;
      d.agent = i;
      d.attack_start_episode = fed.attack_start(i);
      const std::optional<Time> sent = fed.attack_sent(i);
      if (sent) {
        d.attack_start_seconds = to_seconds(*sent);
        d.attack_start_round = fed.attack_round(i);
      }
      // The decision from which it stays flagged: the one after its last clearing.
      std::size_t from = ds.size();
      while (from > 0 && ds[from - 1]->flagged) --from;
      if (from < ds.size()) {
        const DetectionDecision& at = *ds[from];
        d.detected_round = at.round;
        d.detected_seconds = to_seconds(at.time);
        const auto& e = ended[static_cast<std::size_t>(i)];
        const auto done = std::upper_bound(e.begin(), e.end(), at.time) - e.begin();
        d.latency_episodes = static_cast<int>(done) - (d.attack_start_episode - 1);
        d.flagged_before_attack = !sent || at.time < *sent;
        if (sent) {
          d.latency_seconds = to_seconds(at.time - *sent);
          const long ka = *d.attack_start_round;
          d.latency_rounds =
              at.round >= ka ? rounds_in(ka, at.round) : -rounds_in(at.round, ka - 1);
        }
      }
      r.detection_adversaries.push_back(d);
    } else {
      HonestDetection h;
      h.agent = i;
      std::size_t next = 0;
      bool state = false;
      for (Time t : closes) {
        while (next < ds.size() && ds[next]->time <= t) state = ds[next++]->flagged;
        h.rounds_flagged += state ? 1 : 0;
      }
      h.flagged_at_end = !ds.empty() && ds.back()->flagged;
      flagged_rounds += h.rounds_flagged;
      r.honest_agent_rounds += static_cast<long>(closes.size());
      r.honest_flagged_at_end += h.flagged_at_end ? 1 : 0;
      r.detection_honest.push_back(h);
    }
  }
  if (r.honest_agent_rounds > 0)
    r.false_alarm_rate = static_cast<double>(flagged_rounds) / r.honest_agent_rounds;
  // Mean communication intervals (ComA after pre-train; the interval response over the run).
  if (!r.coma && r.response != "interval") return;
  const int from_episode = r.coma ? s.coma.wait_train : 0;
  double adv_sum = 0, hon_sum = 0;
  long adv_n = 0, hon_n = 0;
  for (const auto& e : r.episodes) {
    if (e.episode <= from_episode) continue;
    (fed.is_adversary(e.agent) ? adv_sum : hon_sum) += e.interval;
    ++(fed.is_adversary(e.agent) ? adv_n : hon_n);
  }
  if (adv_n > 0) r.mean_comm_adversarial = adv_sum / adv_n;
  if (hon_n > 0) r.mean_comm_honest = hon_sum / hon_n;
}
}  // namespace

namespace {
// Round times, and the simulated time at which the honest agents' training win ratio (each
// over its last `window` episodes, averaged over honest agents) first reaches the target.
void compute_timing(const Scenario& s, const Federation& fed, RunResult& r) {
  double dur = 0, period = 0;
  long nd = 0, np = 0;
  Time last_close = -1;
  for (const auto& rr : r.rounds) {
    dur += to_seconds(rr.closed - rr.opened);
    ++nd;
    if (last_close >= 0 && rr.closed > last_close) {
      period += to_seconds(rr.closed - last_close);
      ++np;
    }
    last_close = std::max(last_close, rr.closed);
  }
  if (nd > 0) r.mean_round_duration_seconds = dur / nd;
  if (np > 0) r.mean_round_period_seconds = period / np;
  const int window = s.target_window;
  std::vector<const EpisodeRecord*> order;
  for (const auto& e : r.episodes) order.push_back(&e);
  std::stable_sort(order.begin(), order.end(), [](const EpisodeRecord* a, const EpisodeRecord* b) {
    return a->sim_time < b->sim_time;
  });
  std::vector<std::vector<int>> wins(s.n_agents);
  std::vector<int> sum(s.n_agents, 0);
  int honest = 0;
  for (int i = 0; i < s.n_agents; ++i) honest += fed.is_adversary(i) ? 0 : 1;
  int ready = 0;
  long total = 0;  // sum of sum[i] over honest agents
  for (const EpisodeRecord* e : order) {
    if (fed.is_adversary(e->agent)) continue;
    auto& w = wins[e->agent];
    w.push_back(e->win ? 1 : 0);
    sum[e->agent] += e->win ? 1 : 0;
    total += e->win ? 1 : 0;
    if (static_cast<int>(w.size()) > window) {
      sum[e->agent] -= w[w.size() - 1 - window];
      total -= w[w.size() - 1 - window];
    }
    if (static_cast<int>(w.size()) == window) ++ready;
    if (ready < honest) continue;
    // The exact ratio, from integers, decides when it is clearly short of the target; near it, the
    // mean is summed as always (agent order), so the reported time does not depend on this
    // shortcut.
    if (static_cast<double>(total) / window / honest < s.target_win_ratio - 1e-9) continue;
    double m = 0;
    for (int i = 0; i < s.n_agents; ++i)
      if (!fed.is_adversary(i)) m += static_cast<double>(sum[i]) / window;
    if (m / honest >= s.target_win_ratio) {
      r.time_to_target_seconds = to_seconds(e->sim_time);
      r.episode_at_target = e->episode;
      break;
    }
  }
}
}  // namespace

PreparedRun::PreparedRun() = default;
PreparedRun::~PreparedRun() = default;

std::unique_ptr<PreparedRun> prepare_run(const Scenario& s) {
  auto run = std::make_unique<PreparedRun>();
  run->sim = std::make_unique<Simulation>();
  run->sim->set_workers(s.threads);
  run->net = make_network(s.network, s.n_agents, s.seed);
  FederationConfig fc;
  fc.seed = s.seed;
  fc.episodes = s.episodes;
  fc.max_steps = s.max_steps;
  fc.alpha_schedule = s.alpha_schedule;
  fc.alpha_t = s.alpha_t;
  fc.alpha_min = s.alpha_min;
  fc.aggregation_time = from_seconds(s.aggregation_time);
  fc.strategy = s.strategy;
  fc.rounds = s.rounds;
  fc.deadline = from_seconds(s.deadline);
  fc.reply_timeout = from_seconds(s.reply_timeout);
  fc.barrier_timeout = from_seconds(s.barrier_timeout_effective());
  fc.eval_every = s.eval_every;
  fc.coma = s.coma;
  fc.aggregator = s.aggregator;
  fc.detector = s.detector;
  fc.response = s.response;
  fc.header_bytes = static_cast<std::uint64_t>(s.network.header_bytes);
  fc.bytes_per_value = static_cast<std::uint64_t>(s.network.bytes_per_value);
  fc.learner = s.learner;
  fc.availability = s.network.availability;

  std::vector<AgentSetup> setups;
  for (int i = 0; i < s.n_agents; ++i) {
    AgentSetup a;
    a.env = make_environment(s, i);
    a.policy = make_policy(s, *a.env);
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
  run->fed = std::make_unique<Federation>(*run->sim, *run->net, fc, std::move(setups));
  run->fed->start();
  return run;
}

namespace {
// The keys whose values add up to a run's simulated time, in the order a message names them.
const std::vector<std::string> kTimeKeys = {"timing.step_time",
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

RunResult run_once(const Scenario& s, const ProgressFn& progress, const ObserveFn& observe) {
  const auto wall0 = std::chrono::steady_clock::now();
  auto run = prepare_run(s);
  if (observe) observe(*run->fed);
  Simulation& sim = *run->sim;
  sim.trace().keep_records(s.events);
  NetworkModel* net = run->net.get();
  Federation& fed = *run->fed;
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
  if (!fed.finished()) {
    throw std::runtime_error(
        "the run stopped before every agent finished its episodes (an agent waits for a "
        "message that was lost: set federation.reply_timeout, or use a reliable transport)");
  }

  RunResult r;
  r.sim_time_seconds = to_seconds(sim.last_event_time());
  r.events = sim.events_executed();
  const NetworkStats& ns = net->stats();
  r.messages = ns.messages;
  r.bytes = ns.bytes;
  r.retransmissions = ns.retransmissions;
  r.lost = ns.lost;
  r.episodes = fed.take_episodes();
  r.rounds = fed.rounds();
  r.consensus = fed.consensus();
  r.cross_evals = fed.counters().cross_evals;
  r.late_updates = fed.counters().late_updates;
  r.reply_timeouts = fed.counters().reply_timeouts;
  r.aggregated_replies = fed.counters().replies;
  r.fallback_replies = fed.counters().fallback_replies;
  r.coma = s.strategy == "coma";
  if (s.detects()) compute_detection(s, fed, r);
  compute_timing(s, fed, r);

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

  // Evaluation of each agent's final parameters in its own environment.
  std::vector<const Params*> honest;
  std::vector<double> wr, twr, msf;
  std::vector<TrajectoryPanel> panels;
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
    const auto* nav = dynamic_cast<const AutoNav*>(env.get());
    TrajectoryPanel panel;
    for (int e = 0; e < s.eval_episodes; ++e) {
      const EpisodeOutcome o =
          run_episode(*env, fed.policy(i), rng, s.eval_greedy, s.max_steps, nullptr);
      wins += o.win ? 1 : 0;
      ret += o.total_reward;
      flown += o.progress;
      if (nav != nullptr && e < kSvgPathsPerAgent) panel.paths.push_back(nav->path());
    }
    if (nav != nullptr) {
      a.mean_safe_flight = s.eval_episodes > 0 ? flown / s.eval_episodes : 0.0;
      panel.title = fmt::format("agent {} {}, {}, MSF {:.1f} m", i, nav->plan().name, a.role,
                                *a.mean_safe_flight);
      panel.plan = &s.floorplans.at(static_cast<std::size_t>(i));
      panels.push_back(std::move(panel));
    }
    if (s.strategy == "coma") {
      const std::vector<double>& rj = fed.eval_rewards()[static_cast<std::size_t>(i)];
      // Pre-train cross-evaluations happen every base_comm episodes up to wait_train.
      const std::size_t pre = std::min<std::size_t>(
          rj.size(), static_cast<std::size_t>(s.coma.wait_train / s.coma.base_comm));
      auto mean = [&](std::size_t n) {
        double t = 0.0;
        for (std::size_t q = 0; q < n; ++q) t += rj[q];
        return t / static_cast<double>(n);
      };
      if (pre > 0) a.cross_eval_reward_pretrain = mean(pre);
      if (!rj.empty()) a.cross_eval_reward = mean(rj.size());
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
      if (a.mean_safe_flight) msf.push_back(*a.mean_safe_flight);
    }
    r.agents.push_back(a);
  }
  r.win_ratio = mean(wr);
  r.train_win_ratio = mean(twr);
  if (s.env_kind == "autonav") {
    r.mean_safe_flight = mean(msf);
    r.trajectories_svg = trajectories_svg(panels);
  }
  const Params consensus = mean_params(honest);
  r.consensus_std = element_std(consensus);
  r.consensus_norm = consensus.norm();
  if (const auto* tab = dynamic_cast<const TabularSoftmaxPolicy*>(&fed.policy(0))) {
    const Params initial = make_policy(s, fed.environment(0))->params();
    if (const auto d = policy_disagreement(honest, initial, tab->num_actions())) {
      r.policy_disagreement = d->mean_tv;
      r.visited_states = d->visited_states;
    }
  }
  for (int i = 0; i < s.n_agents; ++i)
    if (!fed.params(i).allFinite()) r.non_finite_agents.push_back(i);
  for (const ConsensusSample& c : r.consensus)
    if (!std::isfinite(c.norm) || !std::isfinite(c.std)) {
      r.consensus_overflow_round = c.round;
      r.consensus_overflow_seconds = to_seconds(c.time);
      break;
    }

  Fingerprint pf;
  for (int i = 0; i < s.n_agents; ++i) {
    const Params& p = fed.params(i);
    pf.add_u64(static_cast<std::uint64_t>(p.size()));
    for (Eigen::Index j = 0; j < p.size(); ++j) pf.add_double(p[j]);
  }
  r.params_fingerprint = pf.hex();
  if (s.events) {
    std::string csv = "time_ns,kind,entity,a,b\n";
    for (const TraceRecord& e : sim.trace().records())
      fmt::format_to(std::back_inserter(csv), "{},{},{},{},{}\n", e.time,
                     sim.trace().kind_name(e.kind), e.entity, e.a, e.b);
    r.events_csv = std::move(csv);
  }
  Fingerprint& tf = sim.trace().fingerprint();
  tf.add_string(r.params_fingerprint);
  r.fingerprint = tf.hex();
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

void apply_baseline(RunResult& r, const RunResult& twin) {
  r.baseline_win_ratio = twin.win_ratio;
  r.p_sa = probability_successful_attack(r.win_ratio, twin.win_ratio);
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
