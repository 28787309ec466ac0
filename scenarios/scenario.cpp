#include "scenarios/scenario.hpp"

#include <fmt/core.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "engine/process.hpp"
#include "engine/time.hpp"
#include "scenarios/environments.hpp"
#include "scenarios/input_error.hpp"
#include "scenarios/traces.hpp"

#ifndef FEDRL_SOURCE_DIR
#define FEDRL_SOURCE_DIR "."
#endif

namespace fedrl {

std::string data_root() {
  const char* env = std::getenv("FEDRL_DATA");
  if (env != nullptr && *env != '\0') return env;
  // An installed fedrl (PREFIX/bin/fedrl) has its data in PREFIX/share/fedrl.
  static const std::string installed = [] {
    const std::string dir = executable_dir();
    const std::string share = dir + "/../share/fedrl";
    return !dir.empty() && std::filesystem::is_directory(share + "/scenarios") ? share : "";
  }();
  return installed.empty() ? std::string(FEDRL_SOURCE_DIR) : installed;
}

bool Scenario::is_adversary(int agent) const {
  for (const auto& a : adversaries)
    if (a.agent == agent) return true;
  return false;
}

double Scenario::barrier_timeout_effective() const {
  if (barrier_timeout > 0.0) return barrier_timeout;
  return network.reliable ? 0.0 : reply_timeout;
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

namespace {
// Refuses a defense whose rule cannot work even in a round with every agent (c inputs per reply).
void check_defense(const ParamSet& p, const Scenario& s) {
  const AggregatorConfig& a = s.aggregator;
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
  if (a.name == "multi_krum" && a.q > c - a.f)
    p.fail("defense.q", "at most c - f = " + std::to_string(c - a.f) + " for " + where,
           std::to_string(a.q));
}

// Refuses a detector without what it looks at, and responses that would fight ComA's own.
void check_detector(const ParamSet& p, const Scenario& s) {
  const auto det = make_detector(s.detector);
  const bool reports = det != nullptr && det->uses_reports();
  const std::string name = "defense.detector = \"" + s.detector.name + "\"";
  if (reports && s.strategy != "coma" && s.eval_every == 0)
    p.fail(p.is_set("defense.eval_every") ? "defense.eval_every" : "defense.detector",
           "defense.eval_every >= 1 (or federation.strategy = \"coma\") with " + name +
               " (it needs cross-evaluations)",
           "defense.eval_every = 0 with federation.strategy = \"" + s.strategy + "\"");
  if (!reports && s.eval_every > 0)
    p.fail("defense.eval_every",
           "0 with " + name + " (cross-evaluations only serve a detector on rewards: reward_cusum)",
           std::to_string(s.eval_every));
  if (det != nullptr && s.response == "interval" && s.strategy == "coma")
    p.fail("defense.response",
           "\"exclude\" with " + name +
               " and federation.strategy = \"coma\" (ComA's Alg. 3 sets the intervals itself)",
           "\"interval\"");
}

// Refuses knowledge an attack cannot use, and ALIE's z_max where it is infinite.
void check_knowledge(const ParamSet& p, const AttackConfig& c) {
  const KnowledgeUse use = make_attack(c)->knowledge_use();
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
  if (c.name == "alie" && c.alie_z < 0.0 && std::isinf(alie_z_max(c.n_agents, c.n_adversaries)))
    p.fail("adversary.alie_z",
           "a z >= 0: z_max = Phi^-1((n - s)/n) is infinite for n = " + std::to_string(c.n_agents) +
               " agents and f = " + std::to_string(c.n_adversaries) +
               " adversaries (s = floor(n/2 + 1) - f <= 0)",
           "a negative value (z_max)");
}

// Expands a per-entity list: one value for all, or exactly `n` values.
template <class T>
std::vector<T> per_entity(const ParamSet& p, const std::string& key, const std::vector<T>& v,
                          std::size_t n, const std::string& what) {
  if (v.size() == 1) return std::vector<T>(n, v.front());
  if (v.size() == n) return v;
  p.fail(key, fmt::format("1 value or {} values (one per {})", n, what),
         fmt::format("{} values", v.size()));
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
  for (std::size_t i = 0; i < s.step_time.size(); ++i) {
    const Time step = from_seconds(s.step_time[i]), update = from_seconds(s.update_time[i]);
    try {
      add_time(mul_time(step, s.max_steps), update);
    } catch (const ClockOverflow&) {
      p.fail(blame_key(p, {"timing.step_time", "env.max_steps", "timing.update_time"}),
             "an episode (env.max_steps x timing.step_time + timing.update_time) within " + clock,
             fmt::format("{} x {} s + {} s for agent {}", s.max_steps, s.step_time[i],
                         s.update_time[i], i));
    }
    if (s.strategy != "coma") continue;
    try {
      mul_time(mul_time(step, s.max_steps), s.coma.eval_episodes);
    } catch (const ClockOverflow&) {
      p.fail(blame_key(p, {"coma.eval_episodes", "timing.step_time", "env.max_steps"}),
             "a cross-evaluation (coma.eval_episodes x env.max_steps x timing.step_time) within " +
                 clock,
             fmt::format("{} x {} x {} s for agent {}", s.coma.eval_episodes, s.max_steps,
                         s.step_time[i], i));
    }
  }
}

}  // namespace

std::string resolve_data_file(const ParamSet& p, const std::string& entry,
                              const std::string& shipped_dir) {
  const bool is_path = entry.find('/') != std::string::npos ||
                       (entry.size() > 4 && entry.substr(entry.size() - 4) == ".txt");
  if (!is_path) return data_root() + "/" + shipped_dir + "/" + entry + ".txt";
  return p.resolve_path(entry);
}

Scenario build_scenario(const ParamSet& p) {
  Scenario s;
  s.params = p;
  s.name = p.get_string("run.name");
  s.seed = static_cast<std::uint64_t>(p.get_int("run.seed"));
  s.episodes = static_cast<int>(p.get_int("run.episodes"));
  s.eval_episodes = static_cast<int>(p.get_int("run.eval_episodes"));
  s.eval_greedy = p.get_bool("run.eval_greedy");
  s.baseline = p.get_bool("run.baseline");
  s.events = p.get_bool("run.events");
  s.target_win_ratio = p.get_double("run.target_win_ratio");
  s.target_window = static_cast<int>(p.get_int("run.target_window"));
  s.n_agents = static_cast<int>(p.get_int("federation.n_agents"));
  s.strategy = p.get_string("federation.strategy");
  s.rounds = p.get_string("federation.rounds");
  s.alpha_schedule = p.get_string("federation.alpha_schedule");
  s.alpha_t = p.get_double("federation.alpha_t");
  s.alpha_min = p.get_double("federation.alpha_min");
  s.aggregation_time = p.get_double("federation.aggregation_time");
  s.deadline = p.get_double("federation.deadline");
  s.reply_timeout = p.get_double("federation.reply_timeout");
  s.barrier_timeout = p.get_double("federation.barrier_timeout");
  s.coma.base_comm = static_cast<int>(p.get_int("coma.base_comm"));
  s.coma.wait_train = static_cast<int>(p.get_int("coma.wait_train"));
  s.coma.low_comm = static_cast<int>(p.get_int("coma.low_comm"));
  s.coma.high_comm = static_cast<int>(p.get_int("coma.high_comm"));
  s.coma.r_th = p.get_double("coma.r_th");
  s.coma.eval_episodes = static_cast<int>(p.get_int("coma.eval_episodes"));
  s.coma.eval_greedy = p.get_bool("coma.eval_greedy");
  s.coma.stale = p.get_bool("coma.stale");
  s.coma.window = static_cast<int>(p.get_int("coma.window"));
  s.init_value = p.get_double("federation.init_value");
  s.env_kind = p.get_string("env.kind");
  s.max_steps = static_cast<int>(p.get_int("env.max_steps"));
  const std::size_t n = static_cast<std::size_t>(s.n_agents);

  const auto& mazes = p.get_string_list("env.mazes");
  if (mazes.empty()) p.fail("env.mazes", "at least one maze", "an empty array");
  if (s.env_kind == "autonav") build_autonav(p, s);
  // Each listed maze is read once; the agents that cycle onto it share it.
  std::vector<std::shared_ptr<const Maze>> listed(mazes.size());
  for (std::size_t i = 0; i < n && s.env_kind == "gridworld"; ++i) {
    std::shared_ptr<const Maze>& m = listed[i % mazes.size()];
    if (m == nullptr) {
      const std::string path =
          resolve_data_file(p, mazes[i % mazes.size()], "scenarios/gridworld/mazes");
      try {
        m = std::make_shared<const Maze>(load_maze(path));
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: env.mazes: {}", p.location("env.mazes"), e.what()));
      }
    }
    s.mazes.push_back(m);
  }

  s.learner.optimizer = p.get_string("learner.optimizer");
  s.learner.learning_rate = p.get_double("learner.lr");
  s.learner.gamma = p.get_double("learner.gamma");
  s.learner.entropy = p.get_double("learner.entropy");
  s.learner.clip_norm = p.get_double("learner.clip_norm");
  s.learner.normalize_returns = p.get_bool("learner.normalize_returns");

  s.step_time =
      per_entity(p, "timing.step_time", p.get_double_list("timing.step_time"), n, "agent");
  s.update_time =
      per_entity(p, "timing.update_time", p.get_double_list("timing.update_time"), n, "agent");

  s.network = build_network_spec(p, s.n_agents);
  apply_traces(p, s);  // timing.device_trace, network.availability_trace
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
      a.attack.sigma = p.get_double("adversary.sigma");
      a.attack.knowledge = knowledge[j];
      a.attack.alie_z = p.get_double("adversary.alie_z");
      a.attack.n_agents = s.n_agents;
      a.attack.n_adversaries = static_cast<int>(na);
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
  s.aggregator.name = p.get_string("defense.aggregator");
  s.aggregator.scope = p.get_string("defense.scope");
  s.aggregator.f = static_cast<int>(p.get_int("defense.f"));
  s.aggregator.q = static_cast<int>(p.get_int("defense.q"));
  s.aggregator.tau = p.get_double("defense.tau");
  s.aggregator.clip_iterations = static_cast<int>(p.get_int("defense.clip_iterations"));
  s.aggregator.gm_iterations = static_cast<int>(p.get_int("defense.gm_iterations"));
  s.aggregator.gm_tolerance = p.get_double("defense.gm_tolerance");
  check_defense(p, s);
  s.detector.name = p.get_string("defense.detector");
  s.detector.n_agents = s.n_agents;
  s.detector.cusum_kappa = p.get_double("defense.cusum_kappa");
  s.detector.cusum_h = p.get_double("defense.cusum_h");
  s.detector.reward_kappa = p.get_double("defense.reward_kappa");
  s.detector.reward_h = p.get_double("defense.reward_h");
  s.response = p.get_string("defense.response");
  s.eval_every = static_cast<int>(p.get_int("defense.eval_every"));
  check_detector(p, s);
  // An agent whose update or reply is lost waits forever unless it has a reply timeout.
  if (!s.network.reliable && s.reply_timeout <= 0.0) {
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
  // Every message must cross its link within the clock's range: the largest carries theta.
  const auto env = make_environment(s, 0);
  const auto values = static_cast<std::uint64_t>(make_policy(s, *env)->num_params());
  check_transfer_times(p, s.network,
                       values * static_cast<std::uint64_t>(s.network.bytes_per_value) +
                           static_cast<std::uint64_t>(s.network.header_bytes));
  return s;
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  ParamSet p = ParamSet::from_file(path);
  for (const auto& o : overrides) p.apply_override(o);
  return build_scenario(p);
}

}  // namespace fedrl
