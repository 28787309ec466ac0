#include "scenarios/scenario.hpp"

#include <doctest/doctest.h>

#include "analysis/summary.hpp"
#include "scenarios/params.hpp"
#include "scenarios/runner.hpp"
#include "test_util.hpp"

using namespace fedrl;
using fedrl::test::load_error;
using fedrl::test::scenario_from;

TEST_CASE("defaults and the paper GridWorld scenario") {
  const Scenario d = scenario_from("");
  CHECK(d.n_agents == 12);
  CHECK(d.episodes == 1000);
  CHECK(d.learner.optimizer == "adam");
  CHECK(d.mazes.size() == 12);
  CHECK(d.step_time.size() == 12);
  const Scenario p = load_scenario(data_root() + "/scenarios/paper/gridworld-fedrl.toml", {});
  CHECK(p.n_agents == 12);
  CHECK(p.adversaries.empty());
  CHECK(p.learner.gamma == 0.95);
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
  CHECK(load_error("[federation]\n\nn_agents = 1\n") ==
        "test.toml:3: federation.n_agents: expected an integer in [2, 100000], found 1 (an "
        "integer)");
  CHECK(load_error("[federation]\nn_agents = \"twelve\"\n") ==
        "test.toml:2: federation.n_agents: expected an integer in [2, 100000], found \"twelve\" "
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
  CHECK(s.learner.optimizer == "sgd");
  REQUIRE(s.adversaries.size() == 2);
  CHECK(s.adversaries[1].agent == 2);
  CHECK(s.adversaries[1].attack.lambda == 2.5);
  CHECK(s.adversaries[1].attack.name == "random");
  CHECK(s.params.origin("federation.n_agents").file == "--set");
  CHECK(load_error("", {"federation.n_agents"}).find("--set: expected key=value") == 0);
}

TEST_CASE("the resolved scenario renders every key") {
  ParamSet p;
  for (const auto& spec : param_specs()) CHECK(p.values().count(spec.key) == 1);
  CHECK(to_toml(ParamValue{std::vector<double>{1.0, 0.5}}) == "[1.0, 0.5]");
  CHECK(to_toml(ParamValue{std::string("a\"b")}) == "\"a\\\"b\"");
  CHECK(explain_params().find("federation.n_agents (int, agents) = 12") != std::string::npos);
}

TEST_CASE("the honest twin drops every adversary and nothing else") {
  const Scenario s = scenario_from("[adversary]\nagents = [0]\n[run]\nbaseline = true\n");
  const Scenario t = s.honest_twin();
  CHECK(t.adversaries.empty());
  CHECK(t.seed == s.seed);
  CHECK(t.n_agents == s.n_agents);
  CHECK_FALSE(t.baseline);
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
  CHECK(c.honest_twin().aggregator.name == "median");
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
