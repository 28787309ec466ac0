#include "scenarios/params.hpp"

#include <fmt/core.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>
#include <set>

#include "agents/aggregator.hpp"
#include "agents/attack.hpp"
#include "agents/detector.hpp"
#include "agents/strategy.hpp"
#include "engine/time.hpp"
#include "scenarios/files.hpp"
#include "scenarios/input_error.hpp"

namespace fedrl {

std::string input_location(const std::string& file, int line) {
  return line > 0 ? fmt::format("{}:{}", file, line) : file;
}

std::string input_message(const std::string& file, int line, const std::string& key,
                          const std::string& expected, const std::string& found) {
  return fmt::format("{}: {}{}expected {}, found {}", input_location(file, line), key,
                     key.empty() ? "" : ": ", expected, found);
}

namespace {

using IL = std::vector<std::int64_t>;
using DL = std::vector<double>;
using SL = std::vector<std::string>;

}  // namespace

ParamSpec make_spec(std::string key, ParamType t, ParamValue def, std::string unit, std::string doc,
                    std::optional<double> min, std::optional<double> max,
                    std::vector<std::string> choices, bool min_exclusive) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = t;
  s.def = std::move(def);
  s.unit = std::move(unit);
  s.doc = std::move(doc);
  s.min = min;
  s.max = max;
  s.choices = std::move(choices);
  s.min_exclusive = min_exclusive;
  return s;
}

namespace {
ParamSpec spec(std::string key, ParamType t, ParamValue def, std::string unit, std::string doc,
               std::optional<double> min = std::nullopt, std::optional<double> max = std::nullopt,
               std::vector<std::string> choices = {}, bool min_exclusive = false) {
  return make_spec(std::move(key), t, std::move(def), std::move(unit), std::move(doc), min, max,
                   std::move(choices), min_exclusive);
}

std::vector<ParamSpec> build_specs() {
  using T = ParamType;
  const SL mazes = {"maze00", "maze01", "maze02", "maze03", "maze04", "maze05",
                    "maze06", "maze07", "maze08", "maze09", "maze10", "maze11"};
  std::vector<ParamSpec> v;
  // run
  v.push_back(spec("run.name", T::kString, std::string(""), "", "a label copied into the outputs"));
  v.push_back(spec("run.seed", T::kInt, std::int64_t{1}, "",
                   "root seed; every entity's random stream derives from it", 0.0));
  v.push_back(spec("run.episodes", T::kInt, std::int64_t{1000}, "episodes",
                   "training episodes per agent (one FedRL round per episode)", 1.0));
  v.push_back(spec("run.eval_episodes", T::kInt, std::int64_t{100}, "episodes",
                   "evaluation episodes of each agent's final parameters in its own environment",
                   0.0));
  v.push_back(spec("run.eval_greedy", T::kBool, false, "",
                   "evaluate with the most probable action instead of sampling"));
  v.push_back(spec("run.target_win_ratio", T::kDouble, 0.8, "",
                   "report the simulated time at which the honest agents' training win ratio "
                   "(last target_window episodes each) first reaches this level",
                   0.0, 1.0));
  v.push_back(spec("run.target_window", T::kInt, std::int64_t{20}, "episodes",
                   "window of run.target_win_ratio", 1.0));
  v.push_back(spec("run.events", T::kBool, false, "",
                   "also write DIR/events.csv: every traced event (time, kind, entity, a, b)"));
  v.push_back(spec("run.baseline", T::kBool, false, "",
                   "also run the no-adversary twin (same seed, every agent honest) for p_sa"));
  // federation
  v.push_back(spec("federation.n_agents", T::kInt, std::int64_t{12}, "agents",
                   "number of agents, each in its own environment", 2.0, 100000.0));
  v.push_back(spec("federation.strategy", T::kString, std::string("fedrl"), "",
                   "server strategy: fedrl (paper Alg. 1) or coma (ComA-FedRL, Alg. 2-3)",
                   std::nullopt, std::nullopt, strategy_names()));
  v.push_back(spec("federation.rounds", T::kString, std::string("sync"), "",
                   "sync: wait for every expected update; deadline: close a round at "
                   "federation.deadline; async: answer each update at once",
                   std::nullopt, std::nullopt, {"sync", "deadline", "async"}));
  v.push_back(spec("federation.deadline", T::kDouble, 1.0, "s",
                   "deadline rounds: time from a round's first update to its close", 0.0,
                   std::nullopt, {}, true));
  v.push_back(spec("federation.reply_timeout", T::kDouble, 0.0, "s",
                   "an agent waiting longer for the server goes on alone (0: wait forever)", 0.0));
  v.push_back(spec("federation.barrier_timeout", T::kDouble, 0.0, "s",
                   "a cross-evaluation round (a barrier) closes this long after its first update "
                   "with the updates that arrived, and decides with the reports that arrived this "
                   "long after the longest evaluation can end (0: wait for every message; under "
                   "network.transport = \"lossy\": federation.reply_timeout)",
                   0.0));
  v.push_back(spec("federation.alpha_schedule", T::kString, std::string("linear"), "",
                   "linear: alpha decays from 1 to its floor at round alpha_t; constant: the floor",
                   std::nullopt, std::nullopt, {"linear", "constant"}));
  v.push_back(spec("federation.alpha_t", T::kDouble, 100.0, "rounds",
                   "round at which the linear alpha schedule reaches its floor", 0.0, std::nullopt,
                   {}, true));
  v.push_back(spec("federation.alpha_min", T::kDouble, 0.0, "",
                   "floor of alpha: both schedules stop at max(1/m, alpha_min); 0 is the "
                   "paper's 1/m (each peer then weighs beta = (1 - alpha)/(m - 1))",
                   0.0, 1.0));
  v.push_back(spec("federation.aggregation_time", T::kDouble, 0.0005, "s",
                   "server time to aggregate one round", 0.0));
  v.push_back(
      spec("federation.init_value", T::kDouble, 0.0, "",
           "every agent's initial parameter value, tabular policies (the CNN: autonav.init_seed)"));
  // ComA-FedRL
  v.push_back(spec("coma.base_comm", T::kInt, std::int64_t{8}, "episodes",
                   "pre-train: cross-evaluate every base_comm episodes", 1.0));
  v.push_back(spec("coma.wait_train", T::kInt, std::int64_t{600}, "episodes",
                   "pre-train length (no aggregation)", 0.0));
  v.push_back(spec("coma.low_comm", T::kInt, std::int64_t{1}, "episodes",
                   "interval of an agent whose policy evaluates at or above r_th", 1.0));
  v.push_back(spec("coma.high_comm", T::kInt, std::int64_t{8}, "episodes",
                   "interval given to a newly flagged agent (then doubled while flagged)", 1.0));
  // -0.9: in the GridWorld mazes a uniform policy scores about -1.05 and honest pre-trained
  // policies -0.75 and above; sweep-coma-rth.toml traces the trade-off (README). AutoNav's
  // rewards are on another scale: its scenarios set r_th from measured cross-evaluations.
  v.push_back(spec("coma.r_th", T::kDouble, -0.9, "reward",
                   "threshold on an agent's mean cross-evaluated cumulative reward"));
  v.push_back(spec("coma.eval_episodes", T::kInt, std::int64_t{1}, "episodes",
                   "episodes per cross-evaluation", 1.0));
  v.push_back(spec("coma.eval_greedy", T::kBool, false, "",
                   "cross-evaluate with the most probable action (default: sampled)"));
  v.push_back(spec("coma.window", T::kInt, std::int64_t{0}, "evaluations",
                   "average only an agent's last `window` cross-evaluations (0: all, as Alg. 3)",
                   0.0));
  v.push_back(spec("coma.stale", T::kBool, false, "",
                   "also mix in the last parameters of agents that did not communicate"));
  // environment
  v.push_back(spec("env.kind", T::kString, std::string("gridworld"), "",
                   "environment family: gridworld (SPEC 5) or autonav (SPEC 6, keys autonav.*)",
                   std::nullopt, std::nullopt, {"gridworld", "autonav"}));
  v.push_back(spec("env.mazes", T::kStringList, mazes, "",
                   "maze per agent (cycled): a shipped maze name or a path relative to the "
                   "scenario file"));
  v.push_back(spec("env.max_steps", T::kInt, std::int64_t{100}, "steps",
                   "step cap of an episode (reaching it is no win)", 1.0));
  // learner
  v.push_back(spec("learner.optimizer", T::kString, std::string("adam"), "",
                   "sgd (theta += lr * grad) or adam (per agent, state kept across rounds)",
                   std::nullopt, std::nullopt, {"sgd", "adam"}));
  v.push_back(spec("learner.lr", T::kDouble, 0.2, "", "learning rate (step size)", 0.0));
  v.push_back(spec("learner.gamma", T::kDouble, 0.95, "", "discount factor", 0.0, 1.0));
  v.push_back(spec("learner.entropy", T::kDouble, 0.0, "", "weight of the entropy bonus", 0.0));
  v.push_back(spec("learner.clip_norm", T::kDouble, 0.0, "",
                   "clip the gradient to this global norm (0: no clipping)", 0.0));
  v.push_back(spec("learner.normalize_returns", T::kBool, false, "",
                   "normalise the returns of an episode to zero mean and unit variance"));
  // timing
  v.push_back(spec("timing.step_time", T::kDoubleList, DL{0.001}, "s",
                   "time of one environment step, per agent (a single value: every agent)", 0.0));
  v.push_back(spec("timing.update_time", T::kDoubleList, DL{0.002}, "s",
                   "time of one local training update, per agent", 0.0));
  v.push_back(spec("timing.device_trace", T::kString, std::string(""), "",
                   "device capacity trace (CSV, relative to the scenario): per client step and "
                   "update time, upload and download bandwidth, latency; overrides "
                   "timing.step_time, timing.update_time, network.latency and network.bandwidth "
                   "(setting them too is refused); empty: none"));
  v.push_back(spec("timing.trace_mapping", T::kStringList, SL{"by_index"}, "",
                   "which trace client each agent is: by_index (agent i: the i-th client), "
                   "seeded_sample (n distinct clients drawn from the run seed) or n_agents client "
                   "ids"));
  // adversaries
  v.push_back(spec("adversary.agents", T::kIntList, IL{}, "",
                   "indices of the adversarial agents (empty: none)", 0.0));
  v.push_back(spec("adversary.attack", T::kStringList, SL{"adaming"}, "",
                   "attack per adversary (a single value: all)", std::nullopt, std::nullopt,
                   attack_names()));
  v.push_back(spec("adversary.knowledge", T::kStringList, SL{"own"}, "",
                   "per adversary: own (what it infers from its last exchange) or omniscient (it "
                   "sees the honest updates of the round: ipm, alie, min_max, min_sum)",
                   std::nullopt, std::nullopt, {"own", "omniscient"}));
  v.push_back(spec("adversary.lambda", T::kDoubleList, DL{1.0}, "",
                   "scaling factor lambda per adversary", 0.0));
  v.push_back(spec("adversary.start_episode", T::kIntList, IL{1}, "episode",
                   "episode from which each adversary attacks (before it: honest training)", 1.0));
  v.push_back(spec("adversary.norm_match", T::kBool, true, "",
                   "rescale the attack direction to the recovered norm of the honest mean"));
  v.push_back(spec("adversary.fake_eval", T::kBool, true, "",
                   "an attacking adversary reports fake_eval_reward when it cross-evaluates"));
  v.push_back(spec("adversary.fake_eval_reward", T::kDouble, -1.0, "reward",
                   "the reward it reports (the paper's secondary attack)"));
  v.push_back(spec("adversary.before_exchange", T::kString, std::string("initial"), "",
                   "the honest mean an attack uses before the adversary's first exchange (all of "
                   "ComA's pre-train): initial (nothing to recover: it shares the initial "
                   "parameters) or own (its own parameters, trained honestly meanwhile if the "
                   "attack does not train)",
                   std::nullopt, std::nullopt, {"initial", "own"}));
  v.push_back(spec("adversary.sigma", T::kDouble, 1.0, "",
                   "random: standard deviation of the draw; noise: of the noise added", 0.0,
                   std::nullopt, {}, true));
  v.push_back(spec("adversary.alie_z", T::kDouble, -1.0, "",
                   "alie: z in mu_t - z sigma_t (negative: z_max = Phi^-1((n - s)/n), "
                   "s = floor(n/2 + 1) - f, f the number of adversaries)"));
  // defense
  v.push_back(spec("defense.aggregator", T::kString, std::string("mean"), "",
                   "the server's aggregation rule R (theta_i^+ = alpha theta_i^- + (1 - alpha) "
                   "R_i); mean is the paper's smoothing average",
                   std::nullopt, std::nullopt, aggregator_names()));
  v.push_back(spec("defense.scope", T::kString, std::string("others"), "",
                   "others: R_i over the round's inputs j != i; all: one R over all m inputs",
                   std::nullopt, std::nullopt, {"others", "all"}));
  v.push_back(spec("defense.f", T::kInt, std::int64_t{1}, "agents",
                   "the number of adversaries the rule assumes (robust rules need c > 2f inputs "
                   "per reply, krum and multi_krum c > 2f + 2)",
                   0.0));
  v.push_back(spec("defense.q", T::kInt, std::int64_t{0}, "inputs",
                   "multi_krum: the inputs of least score averaged (0: c - f; at most c - f)",
                   0.0));
  v.push_back(spec("defense.tau", T::kDouble, 0.0, "",
                   "centered_clipping: clipping radius (0: the median distance of the inputs to "
                   "the coordinate-wise median)",
                   0.0));
  v.push_back(spec("defense.clip_iterations", T::kInt, std::int64_t{3}, "steps",
                   "centered_clipping: clipping steps L", 1.0));
  v.push_back(spec("defense.gm_iterations", T::kInt, std::int64_t{100}, "steps",
                   "geometric_median: at most this many Weiszfeld steps", 1.0));
  v.push_back(spec("defense.gm_tolerance", T::kDouble, 1e-8, "",
                   "geometric_median: stop when a step moves less than this times the estimate's "
                   "norm",
                   0.0, std::nullopt, {}, true));
  v.push_back(spec("defense.detector", T::kString, std::string("none"), "",
                   "online detector run at the server when a round closes (none: no detector; "
                   "ComA's Alg. 3 still flags under federation.strategy = \"coma\")",
                   std::nullopt, std::nullopt, detector_names()));
  v.push_back(spec("defense.response", T::kString, std::string("exclude"), "",
                   "what a detector's flag does: exclude (the agent's update enters no aggregate; "
                   "it still gets replies) or interval (its interval becomes coma.high_comm, then "
                   "doubles at each of its updates still flagged; back to coma.low_comm when "
                   "cleared)",
                   std::nullopt, std::nullopt, {"exclude", "interval"}));
  v.push_back(spec("defense.cusum_kappa", T::kDouble, 3.0, "",
                   "cusum: drift subtracted from each update's score (a typical update scores 1)",
                   0.0));
  v.push_back(spec("defense.cusum_h", T::kDouble, 10.0, "",
                   "cusum: an agent is flagged while its sum S exceeds h", 0.0, std::nullopt, {},
                   true));
  v.push_back(spec("defense.reward_kappa", T::kDouble, 1.0, "reward",
                   "reward_cusum: drift subtracted from each shortfall below the round's median "
                   "report",
                   0.0));
  v.push_back(spec("defense.reward_h", T::kDouble, 2.0, "reward",
                   "reward_cusum: an agent is flagged while its sum S exceeds h", 0.0, std::nullopt,
                   {}, true));
  v.push_back(spec("defense.eval_every", T::kInt, std::int64_t{0}, "rounds",
                   "also cross-evaluate every round k with k % eval_every == 0 in which every "
                   "agent communicates (a barrier), for reward_cusum (0: only the strategy's)",
                   0.0));
  declare_network_params(v);
  declare_autonav_params(v);
  return v;
}

// Shortest text that reads back to the same double, always with a '.', 'e', "inf" or "nan".
std::string num(double d) {
  std::string s = fmt::format("{}", d);                        // shortest round-trip
  if (s.find_first_of(".en") == std::string::npos) s += ".0";  // a float, not an integer
  return s;
}

// A TOML basic string: quotes and backslashes escaped, and line breaks and tabs, so that a value
// reads back and a message stays on one line.
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '\n') {
      o += "\\n";
    } else if (c == '\r') {
      o += "\\r";
    } else if (c == '\t') {
      o += "\\t";
    } else {
      if (c == '"' || c == '\\') o += '\\';
      o += c;
    }
  }
  return o + "\"";
}

std::string expected_text(const ParamSpec& s) {
  std::string base;
  switch (s.type) {
    case ParamType::kBool:
      base = "true or false";
      break;
    case ParamType::kInt:
      base = "an integer";
      break;
    case ParamType::kDouble:
      base = "a finite number";
      break;
    case ParamType::kString:
      base = "a string";
      break;
    case ParamType::kIntList:
      base = "an integer or an array of integers";
      break;
    case ParamType::kDoubleList:
      base = "a number or an array of numbers";
      break;
    case ParamType::kStringList:
      base = "a string or an array of strings";
      break;
  }
  const bool is_int = s.type == ParamType::kInt || s.type == ParamType::kIntList;
  auto bound = [&](double d) {
    return is_int ? fmt::format("{}", static_cast<std::int64_t>(d)) : fmt::format("{}", d);
  };
  if (s.min && s.max)
    base += " in [" + bound(*s.min) + ", " + bound(*s.max) + "]";
  else if (s.min)
    base += (s.min_exclusive ? " > " : " >= ") + bound(*s.min);
  else if (s.max)
    base += " <= " + bound(*s.max);
  if (!s.choices.empty()) {
    base += " (one of";
    for (std::size_t i = 0; i < s.choices.size(); ++i)
      base += (i ? ", " : " ") + quoted(s.choices[i]);
    base += ")";
  }
  return base;
}

std::string describe_node(const toml::node& n) {
  if (auto v = n.as_integer()) return fmt::format("{} (an integer)", v->get());
  if (auto v = n.as_floating_point()) return num(v->get()) + " (a number)";
  if (auto v = n.as_boolean()) return std::string(v->get() ? "true" : "false") + " (a boolean)";
  if (auto v = n.as_string()) return quoted(v->get()) + " (a string)";
  if (n.is_array()) return "an array";
  if (n.is_table()) return "a table";
  return "a date or time";
}

// Converts one TOML scalar to the spec's element type; nullopt-equivalent via bool return.
bool scalar_to_double(const toml::node& n, double& out) {
  if (auto v = n.as_integer()) {
    out = static_cast<double>(v->get());
    return true;
  }
  if (auto v = n.as_floating_point()) {
    out = v->get();
    return true;
  }
  return false;
}

void check_number(const ParamSpec& s, double d, const std::string& file, int line,
                  const std::string& found) {
  const bool ok = std::isfinite(d) && (!s.min || (s.min_exclusive ? d > *s.min : d >= *s.min)) &&
                  (!s.max || d <= *s.max);
  if (!ok) throw InputError(input_message(file, line, s.key, expected_text(s), found));
}

void check_choice(const ParamSpec& s, const std::string& v, const std::string& file, int line) {
  if (s.choices.empty()) return;
  if (std::find(s.choices.begin(), s.choices.end(), v) == s.choices.end())
    throw InputError(input_message(file, line, s.key, expected_text(s), quoted(v)));
}

// The value of node n for spec s, validated; throws InputError naming file and line.
ParamValue convert(const ParamSpec& s, const toml::node& n, const std::string& file, int line) {
  auto bad = [&]() -> InputError {
    return InputError(input_message(file, line, s.key, expected_text(s), describe_node(n)));
  };
  auto elements = [&](auto&& each) {
    if (auto arr = n.as_array()) {
      for (std::size_t i = 0; i < arr->size(); ++i) each(*arr->get(i));
    } else {
      each(n);
    }
  };
  switch (s.type) {
    case ParamType::kBool:
      if (auto v = n.as_boolean()) return v->get();
      throw bad();
    case ParamType::kInt: {
      auto v = n.as_integer();
      if (!v) throw bad();
      check_number(s, static_cast<double>(v->get()), file, line, describe_node(n));
      return v->get();
    }
    case ParamType::kDouble: {
      double d;
      if (!scalar_to_double(n, d)) throw bad();
      check_number(s, d, file, line, describe_node(n));
      return d;
    }
    case ParamType::kString: {
      auto v = n.as_string();
      if (!v) throw bad();
      check_choice(s, v->get(), file, line);
      return v->get();
    }
    case ParamType::kIntList: {
      IL out;
      elements([&](const toml::node& e) {
        auto v = e.as_integer();
        if (!v)
          throw InputError(input_message(file, line, s.key, expected_text(s), describe_node(e)));
        check_number(s, static_cast<double>(v->get()), file, line, describe_node(e));
        out.push_back(v->get());
      });
      return out;
    }
    case ParamType::kDoubleList: {
      DL out;
      elements([&](const toml::node& e) {
        double d;
        if (!scalar_to_double(e, d))
          throw InputError(input_message(file, line, s.key, expected_text(s), describe_node(e)));
        check_number(s, d, file, line, describe_node(e));
        out.push_back(d);
      });
      return out;
    }
    case ParamType::kStringList: {
      SL out;
      elements([&](const toml::node& e) {
        auto v = e.as_string();
        if (!v)
          throw InputError(input_message(file, line, s.key, expected_text(s), describe_node(e)));
        check_choice(s, v->get(), file, line);
        out.push_back(v->get());
      });
      return out;
    }
  }
  throw bad();
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

void unknown_key(const std::string& key, const std::string& file, int line) {
  throw InputError(input_message(file, line, key,
                                 "a declared key (did you mean '" + closest_key(key) + "'?)",
                                 "an unknown key"));
}

void unknown_section(const std::string& key, const std::string& file, int line) {
  std::string best;
  std::size_t best_d = ~std::size_t{0};
  for (const auto& s : param_specs()) {
    const std::string sec = s.key.substr(0, s.key.find('.'));
    const std::size_t d = edit_distance(key, sec);
    if (d < best_d) {
      best_d = d;
      best = sec;
    }
  }
  throw InputError(input_message(file, line, "[" + key + "]",
                                 "a declared section (did you mean [" + best + "]?)",
                                 "an unknown section"));
}

void read_table(const toml::table& t, const std::string& prefix, ParamSet& out,
                const std::string& file) {
  for (auto&& [k, node] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const int line = static_cast<int>(node.source().begin.line);
    if (const auto* sub = node.as_table()) {
      // A table is a section only if some declared key lives under it.
      const bool section =
          std::any_of(param_specs().begin(), param_specs().end(),
                      [&](const ParamSpec& s) { return s.key.rfind(key + ".", 0) == 0; });
      if (!section) unknown_section(key, file, line);
      read_table(*sub, key, out, file);
      continue;
    }
    const ParamSpec* s = find_spec(key);
    if (s == nullptr) unknown_key(key, file, line);
    out.set(key, convert(*s, node, file, line), ParamOrigin{file, line});
  }
}

// What every key of a kind accepts beyond its declaration, so that validation knows each key's
// real range:
// - an int key is held in a C++ int (32 bits): at most 2147483647, except the seeds (64 bits);
// - a duration (unit "s") enters the nanosecond clock (engine/time.hpp): at most
//   kClockMaxSeconds, and one that must be > 0 at least 1 ns (kClockMinPositiveSeconds).
std::vector<ParamSpec> with_real_ranges(std::vector<ParamSpec> v) {
  static const std::set<std::string> wide = {"run.seed", "autonav.init_seed"};
  for (ParamSpec& s : v) {
    const bool is_int = s.type == ParamType::kInt || s.type == ParamType::kIntList;
    if (is_int && !s.max && wide.count(s.key) == 0)
      s.max = static_cast<double>(std::numeric_limits<int>::max());
    const bool is_number = s.type == ParamType::kDouble || s.type == ParamType::kDoubleList;
    if (is_number && s.unit == "s") {
      if (!s.max) s.max = kClockMaxSeconds;
      if (s.min && *s.min == 0.0 && s.min_exclusive) {
        s.min = kClockMinPositiveSeconds;
        s.min_exclusive = false;
      }
    }
  }
  return v;
}
}  // namespace

const std::vector<ParamSpec>& param_specs() {
  static const std::vector<ParamSpec> specs = with_real_ranges(build_specs());
  return specs;
}

const ParamSpec* find_spec(const std::string& key) {
  for (const auto& s : param_specs())
    if (s.key == key) return &s;
  return nullptr;
}

std::string closest_key(const std::string& key) {
  std::string best;
  std::size_t best_d = ~std::size_t{0};
  for (const auto& s : param_specs()) {
    // Compare against the whole key and against its last component.
    std::size_t d = edit_distance(key, s.key);
    const auto dot = s.key.find('.');
    const auto kdot = key.find('.');
    if (kdot == std::string::npos && dot != std::string::npos)
      d = std::min(d, edit_distance(key, s.key.substr(dot + 1)) + 1);
    if (d < best_d) {
      best_d = d;
      best = s.key;
    }
  }
  return best;
}

ParamSet::ParamSet() {
  for (const auto& s : param_specs()) {
    values_[s.key] = s.def;
    origins_[s.key] = ParamOrigin{"default", 0};
    set_[s.key] = false;
  }
}

ParamSet ParamSet::from_file(const std::string& path) {
  return from_string(read_input_file(path, "a scenario file"), path);
}

ParamSet ParamSet::from_string(const std::string& text, const std::string& file) {
  ParamSet out;
  out.file_ = file;
  toml::table t;
  try {
    t = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw InputError(
        fmt::format("{}:{}: TOML syntax error: {}", file, e.source().begin.line, e.description()));
  }
  read_table(t, "", out, file);
  return out;
}

void ParamSet::apply_override(const std::string& assignment, const ParamOrigin& origin) {
  const std::string& file = origin.file;
  const int line = origin.line;
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(input_message(file, line, "", "key=value", quoted(assignment)));
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  const ParamSpec* s = find_spec(key);
  if (s == nullptr) unknown_key(key, file, line);
  toml::table t;
  try {
    t = toml::parse(std::string_view("v = " + text), std::string_view(file));
  } catch (const toml::parse_error&) {
    // A bare word is a string; it is one word: a line break means a second assignment slipped in.
    if (text.find_first_of("\n\r") != std::string::npos)
      throw InputError(input_message(file, line, key,
                                     "one value (TOML syntax, or a bare word on one line)",
                                     quoted(text) + " (a line break in the value)"));
    t = toml::table{};
    t.insert("v", text);
  }
  // "v = 1\nrun.seed = 2" parses as two keys: only one value may follow "key=".
  if (t.size() != 1)
    throw InputError(input_message(file, line, key, "one value (TOML syntax, or a bare word)",
                                   quoted(text) + " (more than one value)"));
  set(key, convert(*s, *t.get("v"), file, line), origin);
  overrides_.push_back(assignment);
}

void ParamSet::set(const std::string& key, ParamValue v, ParamOrigin origin) {
  values_[key] = std::move(v);
  origins_[key] = std::move(origin);
  set_[key] = true;
}

void ParamSet::reset(const std::string& key) {
  const ParamSpec* s = find_spec(key);
  if (s == nullptr) throw std::logic_error("undeclared parameter " + key);
  values_[key] = s->def;
  origins_[key] = ParamOrigin{"default", 0};
  set_[key] = false;
}

const ParamValue& ParamSet::value(const std::string& k) const {
  auto it = values_.find(k);
  if (it == values_.end()) throw std::logic_error("undeclared parameter " + k);
  return it->second;
}
const ParamOrigin& ParamSet::origin(const std::string& k) const { return origins_.at(k); }
bool ParamSet::is_set(const std::string& k) const { return set_.at(k); }
bool ParamSet::get_bool(const std::string& k) const { return std::get<bool>(value(k)); }
std::int64_t ParamSet::get_int(const std::string& k) const {
  return std::get<std::int64_t>(value(k));
}
double ParamSet::get_double(const std::string& k) const { return std::get<double>(value(k)); }
const std::string& ParamSet::get_string(const std::string& k) const {
  return std::get<std::string>(value(k));
}
const IL& ParamSet::get_int_list(const std::string& k) const { return std::get<IL>(value(k)); }
const DL& ParamSet::get_double_list(const std::string& k) const { return std::get<DL>(value(k)); }
const SL& ParamSet::get_string_list(const std::string& k) const { return std::get<SL>(value(k)); }

std::string ParamSet::dir() const {
  const auto slash = file_.find_last_of('/');
  return slash == std::string::npos ? "." : file_.substr(0, slash);
}

std::string ParamSet::resolve_path(const std::string& path) const {
  return !path.empty() && path[0] == '/' ? path : dir() + "/" + path;
}

std::string ParamSet::location(const std::string& k) const {
  const ParamOrigin& o = origin(k);
  return o.file == "default" && !file_.empty() ? file_ : input_location(o.file, o.line);
}

void ParamSet::fail(const std::string& k, const std::string& expected,
                    const std::string& found) const {
  const bool by_default = origin(k).file == "default" && !file_.empty();
  throw InputError(fmt::format("{}: {}: expected {}, found {}{}", location(k), k, expected, found,
                               by_default ? " (the default)" : ""));
}

std::string type_name(ParamType t) {
  switch (t) {
    case ParamType::kBool:
      return "bool";
    case ParamType::kInt:
      return "int";
    case ParamType::kDouble:
      return "float";
    case ParamType::kString:
      return "string";
    case ParamType::kIntList:
      return "int list";
    case ParamType::kDoubleList:
      return "float list";
    case ParamType::kStringList:
      return "string list";
  }
  return "?";
}

namespace {
struct TomlRender {
  std::string operator()(bool b) const { return b ? "true" : "false"; }
  std::string operator()(std::int64_t i) const { return std::to_string(i); }
  std::string operator()(double d) const { return num(d); }
  std::string operator()(const std::string& s) const { return quoted(s); }
  template <class T>
  std::string operator()(const std::vector<T>& l) const {
    std::string o = "[";
    for (std::size_t i = 0; i < l.size(); ++i) o += (i ? ", " : "") + (*this)(l[i]);
    return o + "]";
  }
};
}  // namespace

std::string to_toml(const ParamValue& v) { return std::visit(TomlRender{}, v); }

namespace {
// The registered components: (key, name, summary) for every strategy, aggregator and attack.
std::vector<std::array<std::string, 3>> components() {
  std::vector<std::array<std::string, 3>> out;
  auto add = [&](const char* key, const auto& table) {
    for (const auto& e : table) out.push_back({key, e.name, e.summary});
  };
  add("federation.strategy", strategy_registry());
  add("defense.aggregator", aggregator_registry());
  add("defense.detector", detector_registry());
  add("adversary.attack", attack_registry());
  return out;
}
}  // namespace

std::string explain_params() {
  std::string out = "fedrl scenario keys (TOML; sections are the part before the dot)\n\n";
  std::string section;
  for (const auto& s : param_specs()) {
    const std::string sec = s.key.substr(0, s.key.find('.'));
    if (sec != section) {
      fmt::format_to(std::back_inserter(out), "[{}]\n", sec);
      section = sec;
    }
    fmt::format_to(std::back_inserter(out), "  {} ({}{}) = {}\n      {}\n      accepts {}\n", s.key,
                   type_name(s.type), s.unit.empty() ? "" : ", " + s.unit, to_toml(s.def), s.doc,
                   expected_text(s));
  }
  out += "\nregistered components (the values of the keys that name them)\n";
  std::string key;
  for (const auto& [k, name, summary] : components()) {
    if (k != key) {
      fmt::format_to(std::back_inserter(out), "[{}]\n", k);
      key = k;
    }
    fmt::format_to(std::back_inserter(out), "  {}: {}\n", name, summary);
  }
  return out;
}

}  // namespace fedrl

namespace fedrl {

std::string explain_params_markdown() {
  std::string out = "| key | type | default | unit | meaning (accepts) |\n|---|---|---|---|---|\n";
  for (const auto& s : param_specs()) {
    std::string def = to_toml(s.def);
    for (auto& c : def)
      if (c == '|') c = '/';
    fmt::format_to(std::back_inserter(out), "| `{}` | {} | `{}` | {} | {} ({}) |\n", s.key,
                   type_name(s.type), def, s.unit, s.doc, expected_text(s));
  }
  out += "\n| key | value | what it is |\n|---|---|---|\n";
  for (const auto& [k, name, summary] : components())
    fmt::format_to(std::back_inserter(out), "| `{}` | `{}` | {} |\n", k, name, summary);
  return out;
}

}  // namespace fedrl
