#include "scenarios/params.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <iterator>

#include "agents/policies.hpp"
#include "envs/task.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "federation/attacks/attack.hpp"
#include "federation/detectors/detector.hpp"
#include "federation/strategies/strategy.hpp"
#include "network/network_params.hpp"

namespace fedrl {

namespace {

using IL = std::vector<std::int64_t>;
using DL = std::vector<double>;
using SL = std::vector<std::string>;

ParamSpec spec(std::string key, ParamType t, ParamValue def, std::string unit, std::string doc,
               std::optional<double> min = std::nullopt, std::optional<double> max = std::nullopt,
               std::vector<std::string> choices = {}, bool min_exclusive = false) {
  return make_spec(std::move(key), t, std::move(def), std::move(unit), std::move(doc), min, max,
                   std::move(choices), min_exclusive);
}

ParamSpecs own_specs() {
  using T = ParamType;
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
  v.push_back(spec("run.target_return", T::kDouble, 475.0, "return",
                   "report the trajectories per agent until the honest agents' mean training "
                   "return (of one round) first reaches this level (CartPole-v1: 475)"));
  v.push_back(spec("run.curve_every", T::kInt, std::int64_t{0}, "rounds",
                   "every curve_every rounds, evaluate each agent's policy greedily (curve.csv: "
                   "the learning curve; 0: none). The evaluation costs no simulated time",
                   0.0));
  v.push_back(spec("run.curve_episodes", T::kInt, std::int64_t{10}, "episodes",
                   "greedy evaluation episodes per point of the learning curve", 1.0));
  v.push_back(spec("run.baseline", T::kBool, false, "",
                   "also run the no-adversary twin (same seed, every agent honest) for p_sa"));
  v.push_back(spec("run.memory_limit", T::kDouble, 0.0, "bytes",
                   "refuse a run or sweep whose memory estimate exceeds this (before it starts); "
                   "0: the machine's memory (MemTotal in /proc/meminfo)",
                   0.0));
  // federation
  v.push_back(spec("federation.n_agents", T::kInt, std::int64_t{12}, "agents",
                   "number of agents, each in its own environment (1: a lone learner)", 1.0,
                   100000.0));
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
                   "network.transport = \"lossy\": until no message it waits for can still "
                   "arrive, docs/model.md)",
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
  // policies -0.75 and above; sweep-coma-rth.toml traces the trade-off (docs/paper.md). AutoNav's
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
                   std::nullopt, std::nullopt, task_names()));
  v.push_back(spec("env.max_steps", T::kInt, std::int64_t{0}, "steps",
                   "step cap of an episode (reaching it is no win: a truncation); 0: the task's "
                   "own (gridworld, autonav 100; cartpole, acrobot 500; mountain_car, pendulum "
                   "200, as Gymnasium's time limits)",
                   0.0));
  // learner
  v.push_back(spec("learner.optimizer", T::kString, std::string("adam"), "",
                   "sgd (theta += lr * grad) or adam (per agent, state kept across rounds)",
                   std::nullopt, std::nullopt, {"sgd", "adam"}));
  v.push_back(spec("learner.lr", T::kDouble, 0.2, "", "learning rate (step size)", 0.0));
  v.push_back(spec("learner.gamma", T::kDouble, 0.95, "", "discount factor", 0.0, 1.0));
  v.push_back(spec("learner.entropy", T::kDouble, 0.0, "", "weight of the entropy bonus", 0.0));
  v.push_back(spec("learner.clip_norm", T::kDouble, 0.0, "",
                   "clip the gradient to this global norm (0: no clipping)", 0.0));
  v.push_back(spec("learner.batch", T::kInt, std::int64_t{1}, "episodes",
                   "episodes per update: GPOMDP over a batch (the mean of their gradients); 1: "
                   "REINFORCE, an update per episode. One round of the federation is one batch",
                   1.0));
  v.push_back(spec("learner.average", T::kString, std::string("episodes"), "",
                   "what a batch's gradient is the mean over: episodes ((1/B) sum over episodes "
                   "and steps, SPEC 12) or steps (the mean over all the batch's steps, as "
                   "FedPG-BR's code computes it)",
                   std::nullopt, std::nullopt, {"episodes", "steps"}));
  v.push_back(spec("learner.normalize_returns", T::kBool, false, "",
                   "normalise the returns of an episode to zero mean and unit variance"));
  // timing
  v.push_back(spec("timing.step_time", T::kDoubleList, DL{0.001}, "s",
                   "time of one environment step, per agent (a single value: every agent)", 0.0));
  v.push_back(spec("timing.update_time", T::kDoubleList, DL{0.002}, "s",
                   "time of one local training update, per agent", 0.0));
  v.push_back(spec("timing.server_step_time", T::kDouble, 0.001, "s",
                   "gradient strategies (fedpg_br): the server's time of one environment step of "
                   "its own episodes",
                   0.0));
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
  v.push_back(spec("defense.eval_every", T::kInt, std::int64_t{0}, "rounds",
                   "also cross-evaluate every round k with k % eval_every == 0 in which every "
                   "agent communicates (a barrier), for reward_cusum (0: only the strategy's)",
                   0.0));
  return v;
}

// Every key, grouped by section in the order each section first appears: the scenario's own keys,
// then each layer's and component's.
ParamSpecs all_specs() {
  std::vector<ParamSpecs> parts = {own_specs(),
                                   registered_params(strategy_registry()),
                                   registered_params(task_registry()),
                                   policy_params(),
                                   registered_params(attack_registry()),
                                   registered_params(aggregator_registry()),
                                   registered_params(detector_registry()),
                                   network_params()};
  std::vector<std::string> sections;
  for (const ParamSpecs& part : parts)
    for (const ParamSpec& s : part) {
      const std::string sec = s.key.substr(0, s.key.find('.'));
      if (std::find(sections.begin(), sections.end(), sec) == sections.end())
        sections.push_back(sec);
    }
  ParamSpecs out;
  for (const std::string& sec : sections)
    for (const ParamSpecs& part : parts)
      for (const ParamSpec& s : part)
        if (s.key.substr(0, s.key.find('.')) == sec) out.push_back(s);
  return out;
}

}  // namespace

namespace {
std::shared_ptr<const ParamTable> build_table() {
  // The seeds are 64-bit; every other int key a C++ int (ParamTable).
  return std::make_shared<const ParamTable>(
      all_specs(), std::vector<std::string>{"run.seed", "autonav.init_seed", "policy.init_seed"});
}
std::shared_ptr<const ParamTable>& table_slot() {
  static std::shared_ptr<const ParamTable> table = build_table();
  return table;
}
}  // namespace

const std::shared_ptr<const ParamTable>& scenario_table() { return table_slot(); }

void refresh_scenario_table() { table_slot() = build_table(); }

const ParamSpecs& param_specs() { return scenario_table()->specs(); }
const ParamSpec* find_spec(const std::string& key) { return scenario_table()->find(key); }
ParamSet default_params() { return ParamSet(scenario_table()); }
ParamSet read_params(const std::string& path) {
  return ParamSet::from_file(scenario_table(), path);
}
ParamSet params_from_string(const std::string& toml_text, const std::string& file) {
  return ParamSet::from_string(scenario_table(), toml_text, file);
}

namespace {
// The registered components: (key, name, summary) for every strategy, aggregator, detector,
// attack and task.
std::vector<std::array<std::string, 3>> components() {
  std::vector<std::array<std::string, 3>> out;
  auto add = [&](const char* key, const auto& table) {
    for (const auto& e : table) out.push_back({key, e.name, e.summary});
  };
  add("federation.strategy", strategy_registry());
  add("defense.aggregator", aggregator_registry());
  add("defense.detector", detector_registry());
  add("adversary.attack", attack_registry());
  add("env.kind", task_registry());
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
  std::string out =
      "# Scenario reference\n\n"
      "Generated by `fedrl explain --markdown` (docs/reference.md; the tests check that it is "
      "current). Every scenario key, by section, then every registered component by the key "
      "that names it.\n\n"
      "| key | type | default | unit | meaning (accepts) |\n|---|---|---|---|---|\n";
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
