#include "scenarios/scenario.hpp"

#include <doctest/doctest.h>

#include "scenarios/params.hpp"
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
