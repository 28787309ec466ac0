#include "scenarios/scenario.hpp"

#include <doctest/doctest.h>

#include "analysis/json.hpp"
#include "engine/params.hpp"
#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
#include "test_util.hpp"

using namespace fedrl;
using fedrl::test::load_error;
using fedrl::test::scenario_from;

TEST_CASE("defaults and the paper GridWorld scenario") {
  const Scenario d = scenario_from("");
  CHECK(d.n_agents == 12);
  CHECK(d.episodes == 1000);
  CHECK(d.federation.learner.optimizer == Optimizer::kAdam);
  CHECK(d.task->make(11)->name() == "gridworld:maze11");
  CHECK(d.step_time.size() == 12);
  const Scenario p = load_scenario(data_root() + "/scenarios/paper/gridworld-fedrl.toml", {});
  CHECK(p.n_agents == 12);
  CHECK(p.adversaries.empty());
  CHECK(p.federation.learner.gamma == 0.95);
  // coma.r_th: one value, docs/model.md's (-0.9), as the default and in the GridWorld ComA
  // scenarios.
  CHECK(d.federation.coma().r_th == -0.9);
  CHECK(ComaConfig{}.r_th == -0.9);
  for (const char* attack : {"none", "adaming", "random", "opposite"}) {
    const Scenario c = load_scenario(
        data_root() + "/scenarios/paper/gridworld-coma-" + std::string(attack) + ".toml", {});
    CHECK(c.federation.coma().r_th == d.federation.coma().r_th);
  }
}

TEST_CASE("unknown keys are rejected with the closest valid name") {
  CHECK(load_error("[federation]\nn_agent = 3\n") ==
        "test.toml:2: federation.n_agent: expected a declared key (did you mean "
        "'federation.n_agents'?), found an unknown key");
  CHECK(load_error("[learnr]\nlr = 0.1\n") ==
        "test.toml:1: [learnr]: expected a declared section (did you mean [learner]?), found an "
        "unknown section");
  CHECK(load_error("", {"run.sed=3"})
            .find("--set: run.sed: expected a declared key (did you "
                  "mean 'run.seed'?)") == 0);
}

TEST_CASE("wrong types and out-of-range values name file, line, key, expected and found") {
  CHECK(load_error("[federation]\n\nn_agents = 0\n") ==
        "test.toml:3: federation.n_agents: expected an integer in [1, 100000], found 0 (an "
        "integer)");
  CHECK(load_error("[federation]\nn_agents = \"twelve\"\n") ==
        "test.toml:2: federation.n_agents: expected an integer in [1, 100000], found \"twelve\" "
        "(a string)");
  CHECK(load_error("[timing]\nstep_time = -0.5\n") ==
        "test.toml:2: timing.step_time: expected a number or an array of numbers in [0, "
        "9223372036], found -0.5 (a number)");
  CHECK(load_error("[learner]\ngamma = 1.5\n") ==
        "test.toml:2: learner.gamma: expected a finite number in [0, 1], found 1.5 (a number)");
  CHECK(load_error("[learner]\nlr = nan\n") ==
        "test.toml:2: learner.lr: expected a finite number >= 0, found nan (a number)");
  CHECK(load_error("[learner]\nlr = inf\n").find("expected a finite number >= 0, found inf") !=
        std::string::npos);
  CHECK(load_error("[learner]\noptimizer = \"rmsprop\"\n") ==
        "test.toml:2: learner.optimizer: expected a string (one of \"sgd\", \"adam\"), found "
        "\"rmsprop\"");
  CHECK(load_error("[run]\neval_greedy = 1\n") ==
        "test.toml:2: run.eval_greedy: expected true or false, found 1 (an integer)");
  CHECK(load_error("[run]\nseed = \n").find("test.toml:2: TOML syntax error") == 0);
}

TEST_CASE("cross-key checks: per-agent lists and adversary indices") {
  CHECK(load_error("[federation]\nn_agents = 3\n[timing]\nstep_time = [0.1, 0.2]\n") ==
        "test.toml:4: timing.step_time: expected 1 value or 3 values (one per agent), found 2 "
        "values");
  CHECK(load_error("[federation]\nn_agents = 3\n[adversary]\nagents = [3]\n") ==
        "test.toml:4: adversary.agents: expected agent indices in [0, 2], found 3");
  CHECK(load_error("[adversary]\nagents = [1, 1]\n") ==
        "test.toml:2: adversary.agents: expected distinct agent indices, found 1 twice");
  CHECK(load_error("[adversary]\nagents = [0, 1]\nlambda = [1, 2, 3]\n") ==
        "test.toml:3: adversary.lambda: expected 1 value or 2 values (one per adversary), found "
        "3 values");
  CHECK(load_error("[env]\nmazes = [\"nosuchmaze\"]\n").find("test.toml:2: env.mazes: ") == 0);
}

TEST_CASE("overrides set any key, parse TOML values and bare words") {
  const Scenario s =
      scenario_from("[federation]\nn_agents = 4\n",
                    {"federation.n_agents=5", "learner.optimizer=sgd", "adversary.agents=[0, 2]",
                     "adversary.lambda=[1, 2.5]", "adversary.attack=random"});
  CHECK(s.n_agents == 5);
  CHECK(s.federation.learner.optimizer == Optimizer::kSgd);
  REQUIRE(s.adversaries.size() == 2);
  CHECK(s.adversaries[1].agent == 2);
  CHECK(s.adversaries[1].attack.lambda == 2.5);
  CHECK(s.adversaries[1].attack.name == "random");
  CHECK(s.params.origin("federation.n_agents").file == "--set");
  CHECK(load_error("", {"federation.n_agents"}).find("--set: expected key=value") == 0);
}

TEST_CASE("the resolved scenario renders every key") {
  const ParamSet p = default_params();
  for (const auto& spec : param_specs()) CHECK(p.values().count(spec.key) == 1);
  CHECK(to_toml(ParamValue{std::vector<double>{1.0, 0.5}}) == "[1.0, 0.5]");
  CHECK(to_toml(ParamValue{std::string("a\"b")}) == "\"a\\\"b\"");
  CHECK(explain_params().find("federation.n_agents (int, agents) = 12") != std::string::npos);
}

TEST_CASE("the honest twin drops every adversary and nothing else") {
  // Keys set in every section the twin keeps, adversaries with every adversary.* key set.
  const std::string kept =
      "[run]\nseed = 11\nepisodes = 12\neval_episodes = 3\nbaseline = true\neval_greedy = true\n"
      "[federation]\nn_agents = 5\nalpha_t = 7\nrounds = \"deadline\"\ndeadline = 0.05\n"
      "[env]\nmazes = [\"maze01\", \"maze02\", \"maze04\", \"maze05\", \"maze07\"]\nmax_steps = "
      "60\n"
      "[learner]\nlr = 0.3\noptimizer = \"sgd\"\ngamma = 0.9\n"
      "[timing]\nstep_time = [0.001, 0.002, 0.001, 0.003, 0.001]\n"
      "[network]\nmodel = \"analytic\"\nlatency = [\"0.004\"]\n"
      "[defense]\naggregator = \"median\"\n";
  const std::string adversaries =
      "[adversary]\nagents = [1, 3]\nattack = [\"random\", \"adaming\"]\nlambda = [2, 4]\n"
      "start_episode = 3\n";
  const Scenario s = scenario_from(kept + adversaries);
  REQUIRE(s.adversaries.size() == 2);
  const Scenario t = s.honest_twin();
  CHECK(t.adversaries.empty());
  CHECK_FALSE(t.baseline);
  // Every key: adversary.* back to its default and not set, run.baseline false, every other key
  // with the value and origin (file and line) it had.
  const ParamSet defaults = default_params();
  int compared = 0;
  for (const auto& spec : param_specs()) {
    INFO(spec.key);
    if (spec.key.rfind("adversary.", 0) == 0) {
      CHECK_FALSE(t.params.is_set(spec.key));
      CHECK(to_toml(t.params.value(spec.key)) == to_toml(defaults.value(spec.key)));
    } else if (spec.key == "run.baseline") {
      CHECK(to_toml(t.params.value(spec.key)) == "false");
    } else {
      CHECK(to_toml(t.params.value(spec.key)) == to_toml(s.params.value(spec.key)));
      CHECK(t.params.is_set(spec.key) == s.params.is_set(spec.key));
      CHECK(t.params.location(spec.key) == s.params.location(spec.key));
      compared += s.params.is_set(spec.key) ? 1 : 0;
    }
  }
  CHECK(compared == 17);
  // And it runs as the scenario written without its adversaries: the same trace, parameters,
  // evaluation and per-agent figures.
  const RunResult a = run_once(t);
  const RunResult b = run_once(scenario_from(kept, {"run.baseline=false"}));
  CHECK(a.fingerprint == b.fingerprint);
  CHECK(a.win_ratio == b.win_ratio);
  CHECK(a.train_win_ratio == b.train_win_ratio);
  CHECK(a.consensus_std == b.consensus_std);
  CHECK(a.late_updates == b.late_updates);
  REQUIRE(a.agents.size() == 5);
  REQUIRE(b.agents.size() == 5);
  for (int i = 0; i < 5; ++i) {
    CHECK(a.agents[i].role == "honest");
    CHECK(a.agents[i].eval_return == b.agents[i].eval_return);
  }
}

TEST_CASE("twins of scenarios that differ only in their adversaries are one configuration") {
  const std::string base =
      "[run]\nepisodes = 20\neval_episodes = 5\nbaseline = true\n[federation]\nn_agents = 4\n";
  const Scenario a = scenario_from(base, {"adversary.agents=[0]", "adversary.attack=adaming"});
  const Scenario b =
      scenario_from(base, {"adversary.agents=[1, 2]", "adversary.attack=[\"alie\", \"ipm\"]",
                           "adversary.knowledge=omniscient", "adversary.lambda=[11, 2]",
                           "adversary.start_episode=5", "adversary.sigma=3", "adversary.alie_z=2"});
  const Scenario ta = a.honest_twin(), tb = b.honest_twin();
  CHECK(config_json(ta.params) == config_json(tb.params));
  for (const auto& spec : param_specs())
    if (spec.key.rfind("adversary.", 0) == 0) CHECK_FALSE(tb.params.is_set(spec.key));
  // The twin runs as before: the same as the scenario with its adversary list emptied (which
  // keeps the other adversary.* keys), and the same for both.
  const RunResult ra = run_once(ta), rb = run_once(tb);
  const RunResult plain = run_once(scenario_from(
      base, {"adversary.agents=[]", "adversary.attack=random", "run.baseline=false"}));
  CHECK(ra.fingerprint == rb.fingerprint);
  CHECK(ra.fingerprint == plain.fingerprint);
  // What the twin keeps: the defense, the seed.
  const Scenario c = scenario_from(base, {"adversary.agents=[0]", "defense.aggregator=median"});
  CHECK(c.honest_twin().federation.aggregator.name == "median");
  CHECK(config_json(c.honest_twin().params) != config_json(ta.params));
}

TEST_CASE("a defense that cannot work with the scenario's rounds is refused, naming the keys") {
  // trimmed_mean with f = 2 needs c > 4; n = 4 under scope others gives c = 3.
  CHECK(load_error("[federation]\nn_agents = 4\n",
                   {"defense.aggregator=trimmed_mean", "defense.f=2"}) ==
        "--set: defense.f: expected defense.f at most 1 for defense.aggregator = \"trimmed_mean\" "
        "with federation.n_agents = 4 and defense.scope = \"others\" (c = n_agents - 1 = 3 inputs "
        "per reply), found defense.f = 2 (trimmed_mean needs c >= 5 with defense.f = 2)");
  // Scope all gives c = 4: still too few for f = 2; f = 1 works in both scopes.
  CHECK(load_error("[federation]\nn_agents = 4\n",
                   {"defense.aggregator=trimmed_mean", "defense.f=2", "defense.scope=all"})
            .find("(c = n_agents = 4 inputs per reply)") != std::string::npos);
  CHECK(load_error("[federation]\nn_agents = 4\n", {"defense.aggregator=trimmed_mean"}) == "");
  // krum needs c > 2f + 2: with n = 3 even f = 0 is too many; the message names the file and line.
  CHECK(load_error("[federation]\nn_agents = 3\n[defense]\naggregator = \"krum\"\nf = 0\n") ==
        "test.toml:4: defense.aggregator: expected a rule that works with defense.aggregator = "
        "\"krum\" with federation.n_agents = 3 and defense.scope = \"others\" (c = n_agents - 1 = "
        "2 inputs per reply), found \"krum\", which needs c >= 3 with defense.f = 0");
  // krum with the default f = 1 and n = 5: f is not set, so the aggregator's line is named.
  CHECK(load_error("[federation]\nn_agents = 5\n[defense]\naggregator = \"krum\"\n")
            .find("test.toml:4: defense.aggregator: expected defense.f at most 0 for") == 0);
  CHECK(load_error("[federation]\nn_agents = 6\n", {"defense.aggregator=multi_krum", "defense.q=5"})
            .find("defense.q: expected at most c - f = 4") != std::string::npos);
  CHECK(load_error("", {"defense.aggregator=nope"})
            .find("defense.aggregator: expected a string (one of \"mean\", \"median\"") !=
        std::string::npos);
}

TEST_CASE("a detector without what it looks at, or a response that fights ComA, is refused") {
  CHECK(load_error("", {"defense.detector=reward_cusum"}) ==
        "--set: defense.detector: expected defense.eval_every >= 1 (or federation.strategy = "
        "\"coma\") with defense.detector = \"reward_cusum\" (it needs cross-evaluations), found "
        "defense.eval_every = 0 with federation.strategy = \"fedrl\"");
  CHECK(load_error("[defense]\ndetector = \"reward_cusum\"\neval_every = 0\n") ==
        "test.toml:3: defense.eval_every: expected defense.eval_every >= 1 (or "
        "federation.strategy = \"coma\") with defense.detector = \"reward_cusum\" (it needs "
        "cross-evaluations), found defense.eval_every = 0 with federation.strategy = \"fedrl\"");
  CHECK(load_error("", {"defense.detector=reward_cusum", "defense.eval_every=4"}) == "");
  CHECK(load_error("", {"defense.detector=reward_cusum", "federation.strategy=coma"}) == "");
  CHECK(load_error("[defense]\ndetector = \"cusum\"\neval_every = 2\n") ==
        "test.toml:3: defense.eval_every: expected 0 with defense.detector = \"cusum\" "
        "(cross-evaluations only serve a detector on rewards: reward_cusum), found 2");
  CHECK(load_error("[federation]\nstrategy = \"coma\"\n[defense]\ndetector = \"cusum\"\n"
                   "response = \"interval\"\n") ==
        "test.toml:5: defense.response: expected \"exclude\" with defense.detector = \"cusum\" and "
        "federation.strategy = \"coma\" (ComA's Alg. 3 sets the intervals itself), found "
        "\"interval\"");
  CHECK(load_error("", {"defense.detector=cusum", "defense.response=interval"}) == "");
  CHECK(load_error("", {"defense.detector=nope"})
            .find("defense.detector: expected a string (one of "
                  "\"none\", \"cusum\", \"reward_cusum\", \"history_cusum\", \"foolsgold\", "
                  "\"dnc\", \"fldetector\")") != std::string::npos);
  // The barrier timeout: as set, else derived from what the barrier waits for under a lossy
  // transport (never the reply timeout), else none.
  CHECK(scenario_from("").federation.barrier_timeout == 0);
  CHECK_FALSE(scenario_from("").federation.barrier_derived);
  CHECK(scenario_from("", {"federation.barrier_timeout=0.7"}).federation.barrier_timeout ==
        from_seconds(0.7));
  const Scenario lossy = scenario_from(
      "",
      {"network.transport=lossy", "federation.reply_timeout=0.3", "federation.rounds=deadline"});
  CHECK(lossy.federation.barrier_timeout == 0);
  CHECK(lossy.federation.barrier_derived);
  CHECK_FALSE(scenario_from("", {"network.transport=lossy", "federation.reply_timeout=0.3",
                                 "federation.barrier_timeout=0.7"})
                  .federation.barrier_derived);
}

TEST_CASE("memory estimate: the parts worked by hand, the limit checked before the run") {
  // 4 agents x 150 episodes of GridWorld (81 states x 4 actions = 324 parameters): 64 MiB for
  // fedrl, 600 records x 48 bytes = 28800, 600 lines x 56 bytes = 33600, 4 agents x (324 x 8
  // copies x 8 bytes + 4096) = 99328: 67270592 bytes.
  const std::string small =
      "[run]\nepisodes = 150\n[federation]\nn_agents = 4\n[adversary]\nagents = [2]\n";
  const Scenario s = scenario_from(small);
  CHECK(run_memory(s).total() == 67108864.0 + 28800 + 33600 + 99328);
  // The honest twin keeps its records beside the run's; run.events 8 events x 72 bytes an
  // agent-episode; krum 4 tables of 4 x 4 doubles.
  CHECK(run_memory(scenario_from(small, {"run.baseline=true"})).total() ==
        67108864.0 + 2 * 28800 + 33600 + 99328);
  CHECK(run_memory(scenario_from(small, {"run.events=true"})).total() ==
        67108864.0 + 28800 + 33600 + 99328 + 600 * 8 * 72);
  CHECK(run_memory(scenario_from(small, {"defense.aggregator=krum", "defense.f=0"})).total() ==
        67108864.0 + 28800 + 33600 + 99328 + 4 * 4 * 4 * 8);
  // The limit: a run at its estimate runs, one byte less is refused naming run.memory_limit.
  CHECK(load_error(small, {"run.memory_limit=67270592"}) == "");
  const std::string e = load_error(small, {"run.memory_limit=67270591"});
  CHECK(e.rfind("--set: run.memory_limit: expected a run whose memory estimate fits in "
                "run.memory_limit = 6.72706e+07 bytes (64.2 MiB), found an estimate of 64.2 MiB",
                0) == 0);
  // Without a limit set, the key that makes the largest part grow is blamed.
  CHECK(load_error(small, {"run.memory_limit=1e8", "run.episodes=1000000"})
            .rfind("--set: run.memory_limit:", 0) == 0);
  CHECK(load_error("[federation]\nn_agents = 100000\n", {"run.episodes=100000000"})
            .rfind("--set: run.episodes: expected a run whose memory estimate fits in the "
                   "machine's memory",
                   0) == 0);
}
