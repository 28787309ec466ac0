// The control tasks under every server rule (STYLE lesson 2): MT-FedRL with the MLP policy and
// GPOMDP batches, on a discrete task (CartPole) and a continuous one (Pendulum), runs to its end
// and gives the same bits twice with every registered aggregator and with every registered attack
// (its knowledge as the attack accepts it), under sync and async rounds.
#include <doctest/doctest.h>

#include <cmath>

#include "experiments/runner.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "federation/attacks/attack.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
const char* kControl =
    "[run]\nepisodes = 4\neval_episodes = 2\neval_greedy = true\n"
    "[federation]\nn_agents = 7\nalpha_t = 2\n"
    "[learner]\nlr = 0.01\nbatch = 2\nnormalize_returns = true\ngamma = 0.99\n"
    "[policy]\nhidden = [8]\n"
    "[network]\nmodel = \"analytic\"\nlatency = [\"0.002\"]\n";

void check_twice(const std::vector<std::string>& sets) {
  const Scenario s = test::scenario_from(kControl, sets);
  const RunResult a = run_once(s), b = run_once(s);
  CHECK(a.fingerprint == b.fingerprint);
  CHECK(a.agents.size() == 7);
  REQUIRE(a.episodes.size() == 28);
  // Two trajectories a round, or none for an adversary that does not train.
  for (const EpisodeRecord& e : a.episodes) CHECK((e.trajectories == 2 || e.trajectories == 0));
  for (const EpisodeRecord& e : a.episodes)
    if (a.agents[static_cast<std::size_t>(e.agent)].role == "honest") CHECK(e.trajectories == 2);
  for (const AgentSummary& ag : a.agents)
    if (ag.role == "honest") CHECK(std::isfinite(ag.eval_return));
}
}  // namespace

TEST_CASE("control tasks: every aggregator runs on CartPole and Pendulum, deterministically") {
  for (const char* task : {"cartpole", "pendulum"})
    for (const char* rounds : {"sync", "async"})
      for (const std::string& agg : aggregator_names()) {
        INFO(task << " " << rounds << " " << agg);
        check_twice({std::string("env.kind=") + task, std::string("federation.rounds=") + rounds,
                     "defense.aggregator=" + agg});
      }
}

TEST_CASE("control tasks: every attack runs on CartPole and Pendulum, deterministically") {
  for (const char* task : {"cartpole", "pendulum"})
    for (const std::string& attack : attack_names()) {
      AttackConfig c;
      c.name = attack;
      c.n_agents = 7;
      const bool omniscient = make_attack(c)->knowledge_use() == KnowledgeUse::kOmniscient;
      INFO(task << " " << attack);
      check_twice({std::string("env.kind=") + task, "adversary.agents=[0, 3]",
                   "adversary.attack=" + attack,
                   std::string("adversary.knowledge=") + (omniscient ? "omniscient" : "own")});
    }
}
