#include "scenarios/scenario.hpp"

#include <fmt/core.h>

#include <cmath>
#include <set>

#include "agents/policies.hpp"
#include "analysis/json.hpp"
#include "engine/files.hpp"
#include "engine/fingerprint.hpp"
#include "engine/input_error.hpp"
#include "engine/time.hpp"
#include "engine/trace.hpp"
#include "network/network_params.hpp"
#include "scenarios/memory.hpp"
#include "scenarios/params.hpp"
#include "scenarios/traces.hpp"

namespace fedrl {

bool Scenario::is_adversary(int agent) const {
  for (const auto& a : adversaries)
    if (a.agent == agent) return true;
  return false;
}

bool Scenario::strategy_flags_agents() const {
  const auto s = make_strategy(federation.strategy);
  return s != nullptr && s->flags_agents();
}

bool Scenario::strategy_sets_intervals() const {
  const auto s = make_strategy(federation.strategy);
  return s != nullptr && s->sets_intervals();
}

Scenario Scenario::honest_twin() const {
  Scenario s = *this;
  s.adversaries.clear();
  s.baseline = false;
  for (const ParamSpec& spec : param_specs())
    if (spec.key.rfind("adversary.", 0) == 0) s.params.reset(spec.key);
  s.params.set("run.baseline", false, ParamOrigin{"twin", 0});
  return s;
}

std::vector<std::pair<std::string, std::string>> input_files(const ParamSet& p) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const char* key : {"timing.device_trace", "network.availability_trace", "network.platform"})
    if (!p.get_string(key).empty()) out.emplace_back(key, p.resolve_path(p.get_string(key)));
  // The task's data files, named as its keys name them (a shipped name or a path).
  const std::string& kind = p.get_string("env.kind");
  const auto data = [&](const std::string& key, const std::string& shipped_dir) {
    for (const std::string& e : p.get_string_list(key))
      out.emplace_back(key, resolve_data_file(p, e, shipped_dir));
  };
  if (kind == "gridworld") data("env.mazes", "envs/gridworld/mazes");
  if (kind == "autonav") data("autonav.floorplans", "envs/autonav/floorplans");
  return out;
}

std::string config_hash(const ParamSet& p) {
  Fingerprint f;
  f.add_string(config_json(p));
  // What the files hold, not only their names: a trace edited between two runs is another
  // configuration (an unreadable file gives "", and the run then names it).
  for (const auto& [key, path] : input_files(p)) {
    f.add_string(key);
    f.add_string(file_digest(path));
  }
  return f.hex();
}

namespace {
// Refuses a defense whose rule cannot work even in a round with every agent (c inputs per reply).
void check_defense(const ParamSet& p, const Scenario& s) {
  const AggregatorConfig& a = s.federation.aggregator;
  if (s.n_agents == 1) return;  // every reply is the agent's own parameters (m = 1)
  const bool all = a.scope == "all";
  const int c = all ? s.n_agents : s.n_agents - 1;
  const std::string where = "defense.aggregator = \"" + a.name +
                            "\" with federation.n_agents = " + std::to_string(s.n_agents) +
                            " and defense.scope = \"" + a.scope +
                            "\" (c = " + (all ? "n_agents" : "n_agents - 1") + " = " +
                            std::to_string(c) + " inputs per reply)";
  const int need = make_aggregator(a)->min_inputs();
  if (need > c) {
    AggregatorConfig fewer = a;  // the largest f the rule works with, if any
    while (fewer.f > 0 && make_aggregator(fewer)->min_inputs() > c) --fewer.f;
    const std::string needs =
        " needs c >= " + std::to_string(need) + " with defense.f = " + std::to_string(a.f);
    if (make_aggregator(fewer)->min_inputs() <= c)
      p.fail(p.is_set("defense.f") ? "defense.f" : "defense.aggregator",
             "defense.f at most " + std::to_string(fewer.f) + " for " + where,
             "defense.f = " + std::to_string(a.f) + " (" + a.name + needs + ")");
    p.fail("defense.aggregator", "a rule that works with " + where,
           "\"" + a.name + "\", which" + needs);
  }
  make_aggregator(a)->check_inputs(c, where);
}

// Refuses a detector without what it looks at, and responses that would fight ComA's own.
void check_detector(const ParamSet& p, const Scenario& s) {
  const FederationConfig& f = s.federation;
  const auto det = make_detector(f.detector);
  const bool reports = det != nullptr && det->uses_reports();
  const std::string name = "defense.detector = \"" + f.detector.name + "\"";
  const std::string strategy = f.strategy.name;
  if (reports && !s.strategy_sets_intervals() && f.eval_every == 0)
    p.fail(p.is_set("defense.eval_every") ? "defense.eval_every" : "defense.detector",
           "defense.eval_every >= 1 (or federation.strategy = \"coma\") with " + name +
               " (it needs cross-evaluations)",
           "defense.eval_every = 0 with federation.strategy = \"" + strategy + "\"");
  if (!reports && f.eval_every > 0)
    p.fail("defense.eval_every",
           "0 with " + name + " (cross-evaluations only serve a detector on rewards: reward_cusum)",
           std::to_string(f.eval_every));
  if (det != nullptr && f.response == ResponseKind::kInterval && s.strategy_sets_intervals())
    p.fail("defense.response",
           "\"exclude\" with " + name + " and federation.strategy = \"" + strategy +
               "\" (ComA's Alg. 3 sets the intervals itself)",
           "\"interval\"");
}

// Refuses knowledge an attack cannot use, and ALIE's z_max where it is infinite.
void check_knowledge(const ParamSet& p, const AttackConfig& c) {
  const auto made = make_attack(c);
  const KnowledgeUse use = made->knowledge_use();
  const std::string attack = "adversary.attack = \"" + c.name + "\"";
  // Name the key the user set (the knowledge, else the attack).
  const std::string key =
      p.is_set("adversary.knowledge") ? "adversary.knowledge" : "adversary.attack";
  if (use == KnowledgeUse::kOwn && c.knowledge != "own")
    p.fail(key,
           "adversary.knowledge = \"own\" with " + attack + " (it uses only what it knows itself)",
           "adversary.knowledge = \"" + c.knowledge + "\"");
  if (use == KnowledgeUse::kOmniscient && c.knowledge != "omniscient")
    p.fail(key,
           "adversary.knowledge = \"omniscient\" with " + attack +
               " (it needs the honest updates of the round)",
           "adversary.knowledge = \"" + c.knowledge + "\"");
  made->check();
}

// For a check on several keys: the first of `keys` the user set (in the file, by --set or a
// sweep), else the first; the message then names what the user can change.
std::string blame_key(const ParamSet& p, const std::vector<std::string>& keys) {
  for (const std::string& k : keys)
    if (p.is_set(k)) return k;
  return keys.front();
}

// Durations the run adds to the clock in one piece must fit it (engine/time.hpp): an episode
// (env.max_steps x timing.step_time + timing.update_time) and, for ComA, a cross-evaluation
// (coma.eval_episodes x env.max_steps x timing.step_time). Sums over a run are checked as it runs.
void check_episode_times(const ParamSet& p, const Scenario& s) {
  const std::string clock = fmt::format("the clock's range ({} s)", kClockMaxSeconds);
  const bool cross_evaluates = s.strategy_sets_intervals();  // (builds a strategy: once)
  for (std::size_t i = 0; i < s.step_time.size(); ++i) {
    const Time step = from_seconds(s.step_time[i]), update = from_seconds(s.update_time[i]);
    try {
      add_time(mul_time(step, s.max_steps()), update);
    } catch (const ClockOverflow&) {
      p.fail(blame_key(p, {"timing.step_time", "env.max_steps", "timing.update_time"}),
             "an episode (env.max_steps x timing.step_time + timing.update_time) within " + clock,
             fmt::format("{} x {} s + {} s for agent {}", s.max_steps(), s.step_time[i],
                         s.update_time[i], i));
    }
    if (!cross_evaluates) continue;
    try {
      mul_time(mul_time(step, s.max_steps()), s.federation.coma().eval_episodes);
    } catch (const ClockOverflow&) {
      p.fail(blame_key(p, {"coma.eval_episodes", "timing.step_time", "env.max_steps"}),
             "a cross-evaluation (coma.eval_episodes x env.max_steps x timing.step_time) within " +
                 clock,
             fmt::format("{} x {} x {} s for agent {}", s.federation.coma().eval_episodes,
                         s.max_steps(), s.step_time[i], i));
    }
  }
}

// The federation's rules and timing, as FederationConfig takes them.
FederationConfig federation_config(const ParamSet& p, const Task& task, std::uint64_t seed,
                                   int episodes, bool lossy) {
  FederationConfig f;
  f.seed = seed;
  f.episodes = episodes;
  const int steps = static_cast<int>(p.get_int("env.max_steps"));
  f.max_steps = steps > 0 ? steps : task.max_steps();
  f.strategy.name = p.get_string("federation.strategy");
  f.strategy.params = p;
  ComaConfig& c = f.strategy.coma;
  c.base_comm = static_cast<int>(p.get_int("coma.base_comm"));
  c.wait_train = static_cast<int>(p.get_int("coma.wait_train"));
  c.low_comm = static_cast<int>(p.get_int("coma.low_comm"));
  c.high_comm = static_cast<int>(p.get_int("coma.high_comm"));
  c.r_th = p.get_double("coma.r_th");
  c.eval_episodes = static_cast<int>(p.get_int("coma.eval_episodes"));
  c.eval_greedy = p.get_bool("coma.eval_greedy");
  c.stale = p.get_bool("coma.stale");
  c.window = static_cast<int>(p.get_int("coma.window"));
  const std::string& rounds = p.get_string("federation.rounds");
  f.rounds = rounds == "async"      ? RoundMode::kAsync
             : rounds == "deadline" ? RoundMode::kDeadline
                                    : RoundMode::kSync;
  f.alpha_schedule = p.get_string("federation.alpha_schedule");
  f.alpha_t = p.get_double("federation.alpha_t");
  f.alpha_min = p.get_double("federation.alpha_min");
  f.aggregation_time = from_seconds(p.get_double("federation.aggregation_time"));
  f.deadline = from_seconds(p.get_double("federation.deadline"));
  const double reply_timeout = p.get_double("federation.reply_timeout");
  f.reply_timeout = from_seconds(reply_timeout);
  // The barrier timeout: federation.barrier_timeout, or if it is 0 under a lossy transport (where a
  // barrier that lost a message would wait forever) derived from what the barrier waits for.
  const double barrier = p.get_double("federation.barrier_timeout");
  f.barrier_timeout = from_seconds(barrier);
  f.barrier_derived = barrier == 0.0 && lossy;
  f.server_step_time = from_seconds(p.get_double("timing.server_step_time"));
  f.eval_every = static_cast<int>(p.get_int("defense.eval_every"));
  f.header_bytes = static_cast<std::uint64_t>(p.get_int("network.header_bytes"));
  f.bytes_per_value = static_cast<std::uint64_t>(p.get_int("network.bytes_per_value"));
  LearnerConfig& l = f.learner;
  l.optimizer = p.get_string("learner.optimizer") == "sgd" ? Optimizer::kSgd : Optimizer::kAdam;
  l.learning_rate = p.get_double("learner.lr");
  l.gamma = p.get_double("learner.gamma");
  l.entropy = p.get_double("learner.entropy");
  l.clip_norm = p.get_double("learner.clip_norm");
  l.normalize_returns = p.get_bool("learner.normalize_returns");
  l.batch = static_cast<int>(p.get_int("learner.batch"));
  l.mean_over_steps = p.get_string("learner.average") == "steps";
  f.aggregator.name = p.get_string("defense.aggregator");
  f.aggregator.scope = p.get_string("defense.scope");
  f.aggregator.f = static_cast<int>(p.get_int("defense.f"));
  f.aggregator.params = p;
  f.detector.name = p.get_string("defense.detector");
  f.detector.params = p;
  f.response = p.get_string("defense.response") == "interval" ? ResponseKind::kInterval
                                                              : ResponseKind::kExclude;
  return f;
}

}  // namespace

namespace {
// The memory estimate of run_memory (docs/inputs.md, "Memory").
// Per agent: the policy's parameters, its gradient, Adam's two moments, the server's copy of its
// latest update, its reply and the aggregation's working copies: about eight vectors of the
// parameters, and a few kB of fixed state (environment, streams, buffers).
constexpr double kParamCopies = 8;
constexpr double kAgentFixed = 4096;
// run.events keeps every traced event: a run traces about 8 per agent-episode (episode begin and
// end, send and receive both ways, its share of the rounds and cross-evaluations), each kept as a
// record and then as a line of events.csv.
constexpr double kEventsPerEpisode = 8;
constexpr double kEventLine = 40;
// episodes.csv: about 48 characters a record (outputs.cpp reserves that), intervals.csv a few more.
constexpr double kEpisodeLine = 56;
// fedrl itself: code, libraries, thread stacks, the scenario.
constexpr double kProcess = 64.0 * 1024 * 1024;
}  // namespace

MemoryEstimate run_memory(const Scenario& s) {
  const ParamSet& p = s.params;
  const double n = s.n_agents, episodes = s.episodes;
  const double values = static_cast<double>(make_policy(p, *s.task->make(0))->num_params());
  const bool twin = s.baseline && !s.adversaries.empty();
  const std::string grows = p.is_set("run.episodes") ? "run.episodes" : "federation.n_agents";
  MemoryEstimate e;
  e.parts.push_back({"fedrl itself", kProcess, grows});
  // The main run's records are kept while its twin runs and keeps its own.
  const double records = (twin ? 2 : 1) * n * episodes;
  e.parts.push_back({fmt::format("episode records ({:g} agents x {:g} episodes{} x {} bytes)", n,
                                 episodes, twin ? " x 2 with the twin" : "", sizeof(EpisodeRecord)),
                     records * static_cast<double>(sizeof(EpisodeRecord)), grows});
  e.parts.push_back({fmt::format("episodes.csv ({} bytes a record)", kEpisodeLine),
                     n * episodes * kEpisodeLine, grows});
  if (s.events)
    e.parts.push_back(
        {fmt::format("run.events ({} events an agent-episode x {} bytes)", kEventsPerEpisode,
                     sizeof(TraceRecord) + kEventLine),
         n * episodes * kEventsPerEpisode * (static_cast<double>(sizeof(TraceRecord)) + kEventLine),
         "run.events"});
  e.parts.push_back({fmt::format("agents ({:g} x ({:g} parameters x {:g} copies x 8 bytes + {:g} "
                                 "bytes))",
                                 n, values, kParamCopies, kAgentFixed),
                     n * (values * kParamCopies * 8 + kAgentFixed), "federation.n_agents"});
  // Krum's scores: the pairwise distances, their order and prefix sums, c x c each.
  const std::string& rule = s.federation.aggregator.name;
  if (rule == "krum" || rule == "multi_krum")
    e.parts.push_back({fmt::format("{}'s pairwise tables (4 x {:g} x {:g} x 8 bytes)", rule, n, n),
                       4 * n * n * 8, "federation.n_agents"});
  return e;
}

Scenario build_scenario(const ParamSet& p) {
  Scenario s(p);
  s.name = p.get_string("run.name");
  s.seed = static_cast<std::uint64_t>(p.get_int("run.seed"));
  s.episodes = static_cast<int>(p.get_int("run.episodes"));
  s.eval_episodes = static_cast<int>(p.get_int("run.eval_episodes"));
  s.eval_greedy = p.get_bool("run.eval_greedy");
  s.baseline = p.get_bool("run.baseline");
  s.events = p.get_bool("run.events");
  s.target_win_ratio = p.get_double("run.target_win_ratio");
  s.target_window = static_cast<int>(p.get_int("run.target_window"));
  s.target_return = p.get_double("run.target_return");
  s.curve_every = static_cast<int>(p.get_int("run.curve_every"));
  s.curve_episodes = static_cast<int>(p.get_int("run.curve_episodes"));
  s.n_agents = static_cast<int>(p.get_int("federation.n_agents"));
  const std::size_t n = static_cast<std::size_t>(s.n_agents);
  s.env_kind = p.get_string("env.kind");
  s.task = make_task(s.env_kind, TaskConfig{p, s.n_agents, s.seed});
  // The policy's size (and its keys' checks): every message must cross its link within the
  // clock's range, and the largest carries theta.
  const auto values = static_cast<std::uint64_t>(make_policy(p, *s.task->make(0))->num_params());

  s.step_time =
      per_entity(p, "timing.step_time", p.get_double_list("timing.step_time"), n, "agent");
  s.update_time =
      per_entity(p, "timing.update_time", p.get_double_list("timing.update_time"), n, "agent");

  s.network = build_network_spec(p, s.n_agents);
  const std::uint64_t max_bytes = values * static_cast<std::uint64_t>(s.network.bytes_per_value) +
                                  static_cast<std::uint64_t>(s.network.header_bytes);
  // timing.device_trace, network.availability_trace
  const AgentTraces traces = load_traces(p, s.n_agents, s.seed, s.network.model);
  if (!traces.device.empty()) {
    s.network.bandwidth_down.assign(n, Dist{});
    for (std::size_t i = 0; i < n; ++i) {
      const DeviceRow& r = traces.device[i];
      s.step_time[i] = r.step_time;
      s.update_time[i] = r.update_time;
      s.network.latency[i] = Dist{Dist::Kind::kConst, r.latency, 0.0};
      s.network.bandwidth[i] = Dist{Dist::Kind::kConst, r.upload, 0.0};
      s.network.bandwidth_down[i] = Dist{Dist::Kind::kConst, r.download, 0.0};
    }
  }
  if (traces.availability) s.network.availability = *traces.availability;
  // What the traces give an agent is blamed on the trace's file, line and column, before the
  // checks below would blame the keys they replace.
  check_traces(p, traces, s.network, s.seed, max_bytes, s.max_steps(), s.episodes);
  s.federation = federation_config(p, *s.task, s.seed, s.episodes, !s.network.reliable);
  s.federation.availability = s.network.availability;
  // The strategy's own keys' checks (e.g. fedpg_br's batch range). A gradient strategy's server
  // aggregates the round's gradients, every agent's: scope all (SPEC 12).
  if (make_strategy(s.federation.strategy)->gradients()) {
    if (p.is_set("defense.scope") && s.federation.aggregator.scope != "all")
      p.fail("defense.scope",
             "\"all\" under federation.strategy = \"" + s.federation.strategy.name +
                 "\" (the server aggregates every agent's gradient)",
             "\"" + s.federation.aggregator.scope + "\"");
    s.federation.aggregator.scope = "all";
  }
  check_episode_times(p, s);
  const auto& advs = p.get_int_list("adversary.agents");
  const std::size_t na = advs.size();
  if (na > 0) {
    const auto attacks =
        per_entity(p, "adversary.attack", p.get_string_list("adversary.attack"), na, "adversary");
    const auto lambdas =
        per_entity(p, "adversary.lambda", p.get_double_list("adversary.lambda"), na, "adversary");
    const auto starts = per_entity(p, "adversary.start_episode",
                                   p.get_int_list("adversary.start_episode"), na, "adversary");
    const auto knowledge = per_entity(p, "adversary.knowledge",
                                      p.get_string_list("adversary.knowledge"), na, "adversary");
    std::set<std::int64_t> seen;
    for (std::size_t j = 0; j < na; ++j) {
      if (advs[j] >= s.n_agents)
        p.fail("adversary.agents", fmt::format("agent indices in [0, {}]", s.n_agents - 1),
               std::to_string(advs[j]));
      if (!seen.insert(advs[j]).second)
        p.fail("adversary.agents", "distinct agent indices", fmt::format("{} twice", advs[j]));
      AdversarySpec a;
      a.agent = static_cast<int>(advs[j]);
      a.attack.name = attacks[j];
      a.attack.lambda = lambdas[j];
      a.attack.norm_match = p.get_bool("adversary.norm_match");
      a.attack.knowledge = knowledge[j];
      a.attack.n_agents = s.n_agents;
      a.attack.n_adversaries = static_cast<int>(na);
      a.attack.params = p;
      check_knowledge(p, a.attack);
      a.start_episode = static_cast<int>(starts[j]);
      a.fake_eval = p.get_bool("adversary.fake_eval");
      a.fake_eval_reward = p.get_double("adversary.fake_eval_reward");
      a.estimate_own = p.get_string("adversary.before_exchange") == "own";
      s.adversaries.push_back(a);
    }
    if (static_cast<int>(na) >= s.n_agents)
      p.fail("adversary.agents", "at least one honest agent",
             fmt::format("{} adversaries among {} agents", na, s.n_agents));
  }
  check_defense(p, s);
  check_detector(p, s);
  // An agent whose update or reply is lost waits forever unless it has a reply timeout.
  if (!s.network.reliable && s.federation.reply_timeout <= 0) {
    if (p.is_set("federation.reply_timeout") || !p.is_set("network.transport"))
      p.fail("federation.reply_timeout",
             "a timeout > 0 with network.transport = \"lossy\" (an agent whose message is lost "
             "would wait forever)",
             "0");
    p.fail("network.transport",
           "\"reliable\" unless federation.reply_timeout > 0 (an agent whose message is lost "
           "would wait forever)",
           "\"lossy\" with federation.reply_timeout = 0");
  }
  check_transfer_times(p, s.network, max_bytes);
  // Last: the memory the run will take, against run.memory_limit or the machine's.
  check_memory(p, run_memory(s), "a run");
  return s;
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  ParamSet p = read_params(path);
  for (const auto& o : overrides) p.apply_override(o);
  return build_scenario(p);
}

}  // namespace fedrl
