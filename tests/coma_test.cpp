#include "agents/coma.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <set>

#include "agents/strategy.hpp"
#include "engine/rng.hpp"
#include "scenarios/runner.hpp"
#include "test_util.hpp"

using namespace fedrl;

TEST_CASE("UpdateCommInt follows Alg. 3, doubling included") {
  ComaConfig c;
  c.low_comm = 1;
  c.high_comm = 8;
  c.r_th = 0.0;
  struct Row {
    std::vector<double> rewards;
    int before;
    int after;
  };
  const std::vector<Row> table = {
      {{0.5, 0.1}, 8, 1},    // above the threshold: low
      {{0.0}, 16, 1},        // at the threshold counts as above
      {{-0.5, 0.1}, 1, 8},   // below, was low: high
      {{-0.5}, 8, 16},       // below, was not low: doubled
      {{-0.5}, 16, 32},      // doubled again
      {{-0.2, -0.2}, 3, 6},  // any non-low interval doubles
      {{}, 5, 5},            // no evaluation yet: unchanged
      {{1.0, -3.0}, 1, 8},   // the mean decides (-1.0 < 0)
      // Doubling stops at the largest int instead of overflowing (coma.high_comm can be that).
      {{-0.5}, 1073741823, 2147483646},
      {{-0.5}, 1073741824, 2147483647},
      {{-0.5}, 2147483647, 2147483647},
  };
  std::vector<std::vector<double>> rewards;
  std::vector<int> comm;
  for (const auto& r : table) {
    rewards.push_back(r.rewards);
    comm.push_back(r.before);
  }
  update_comm_intervals(rewards, c, comm);
  for (std::size_t i = 0; i < table.size(); ++i) {
    INFO("row " << i);
    CHECK(comm[i] == table[i].after);
  }
}

TEST_CASE("UpdateCommInt with a window averages only the most recent evaluations") {
  ComaConfig c;
  c.r_th = 0.0;
  c.window = 2;
  std::vector<std::vector<double>> rewards = {{1.0, 1.0, 1.0, -1.0, -1.0}, {-5.0, 1.0, 0.5}};
  std::vector<int> comm = {1, 8};
  update_comm_intervals(rewards, c, comm);
  CHECK(comm[0] == 8);  // the last two are bad, the history good
  CHECK(comm[1] == 1);  // the last two are good
  c.window = 0;
  comm = {1, 8};
  update_comm_intervals(rewards, c, comm);
  CHECK(comm[0] == 1);   // mean over all: 0.2
  CHECK(comm[1] == 16);  // mean over all: -1.17
}

TEST_CASE("random derangement: a permutation without fixed points, reproducible by seed") {
  for (int n : {2, 3, 5, 12, 40}) {
    Rng r(static_cast<std::uint64_t>(n));
    for (int t = 0; t < 200; ++t) {
      const auto p = random_derangement(n, r);
      REQUIRE(static_cast<int>(p.size()) == n);
      std::set<int> seen(p.begin(), p.end());
      CHECK(static_cast<int>(seen.size()) == n);
      CHECK(*seen.begin() == 0);
      CHECK(*seen.rbegin() == n - 1);
      for (int i = 0; i < n; ++i) CHECK(p[i] != i);
    }
  }
  Rng a(7), b(7), c(8);
  const auto pa = random_derangement(12, a);
  CHECK(pa == random_derangement(12, b));
  CHECK(pa != random_derangement(12, c));
  // Every derangement of 3 elements (there are two) occurs.
  Rng r(1);
  std::set<std::vector<int>> kinds;
  for (int t = 0; t < 100; ++t) kinds.insert(random_derangement(3, r));
  CHECK(kinds.size() == 2);
}

namespace {
// A small ComA federation whose flags are decided by construction: r_th is far above any real
// cumulative reward, and the adversary's fake report is far above r_th, so exactly the agents
// the adversary has evaluated (through the seeded derangement) end up with low intervals.
const char* kComa =
    "[run]\nepisodes = 40\neval_episodes = 5\n"
    "[federation]\nn_agents = 4\nstrategy = \"coma\"\nalpha_schedule = \"constant\"\n"
    "[coma]\nbase_comm = 4\nwait_train = 8\nr_th = 1000.0\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\"]\n"
    "[learner]\nlr = 0.2\nnormalize_returns = true\n"
    "[adversary]\nagents = [0]\nfake_eval_reward = 1.0e6\n";

int interval_at(const RunResult& r, int agent, int episode) {
  for (const auto& e : r.episodes)
    if (e.agent == agent && e.episode == episode) return e.interval;
  return -1;
}
}  // namespace

TEST_CASE("ComA: pre-train has no aggregation; later rounds aggregate only the communicating") {
  const Scenario s = test::scenario_from(kComa);
  auto run = prepare_run(s);
  run->sim->run();
  REQUIRE(run->fed->finished());
  const auto& rounds = run->fed->rounds();
  // Pre-train: cross-evaluations at episodes 4 and 8, m = 0 (no aggregation).
  REQUIRE(rounds.size() >= 2);
  CHECK(rounds[0].round == 4);
  CHECK(rounds[0].m == 0);
  CHECK(rounds[0].cross_eval);
  CHECK(rounds[1].round == 8);
  CHECK(rounds[1].m == 0);
  // During pre-train every agent's interval is base_comm.
  for (const auto& e : run->fed->episodes())
    if (e.episode <= 8) CHECK(e.interval == 4);
  // After pre-train, a round's m is the number of agents with k % comm[i] == 0, alpha = 1/m,
  // and only full rounds cross-evaluate.
  bool heterogeneous = false;
  for (const auto& r : rounds) {
    if (r.round <= 8) continue;
    int expect = 0;
    for (const auto& e : run->fed->episodes())
      if (e.episode == r.round && r.round % e.interval == 0) ++expect;
    CHECK(r.m == expect);
    CHECK(r.alpha == doctest::Approx(1.0 / r.m));
    CHECK(r.cross_eval == (r.m == 4));
    heterogeneous = heterogeneous || r.m < 4;
  }
  CHECK(heterogeneous);
  // The adversary itself is evaluated only by honest agents: flagged after pre-train.
  CHECK(run->fed->comm_intervals()[0] > s.coma.low_comm);
  // Every agent received one cross-evaluation per evaluation round.
  for (const auto& r : run->fed->eval_rewards())
    CHECK(r.size() == run->fed->counters().cross_evals);
}

TEST_CASE("ComA: detection metrics, the stale option and determinism") {
  const Scenario s = test::scenario_from(kComa);
  const RunResult a = run_scenario(s);
  const RunResult b = run_scenario(s);
  CHECK(a.fingerprint == b.fingerprint);
  REQUIRE(a.detection_adversaries.size() == 1);
  const auto& d = a.detection_adversaries[0];
  REQUIRE(d.flagged_from_episode.has_value());
  CHECK(*d.flagged_from_episode == 9);  // flagged from the first episode after pre-train
  CHECK(*d.latency_episodes == 8);      // the attack started at episode 1
  REQUIRE(d.latency_seconds.has_value());
  CHECK(*d.latency_seconds > 0.0);
  CHECK(a.detection_honest.size() == 3);
  for (const auto& h : a.detection_honest) {
    int flagged = 0;
    for (const auto& e : a.episodes)
      if (e.agent == h.agent && e.episode > 8 && e.interval != 1) ++flagged;
    CHECK(h.episodes_flagged == flagged);
    CHECK(h.flagged_at_end == (interval_at(a, h.agent, 40) != 1));
  }
  REQUIRE(a.mean_comm_adversarial.has_value());
  CHECK(*a.mean_comm_adversarial > *a.mean_comm_honest);
  // Each agent's mean cross-evaluated reward: the honest ones were evaluated by the
  // adversary (fake 1e6) at least once in pre-train (2 cross-evaluations, k = 4 and 8).
  REQUIRE(a.agents.size() == 4);
  CHECK(a.agents[0].cross_eval_reward_pretrain.has_value());
  CHECK(*a.agents[0].cross_eval_reward_pretrain < 10.0);  // evaluated honestly by the others
  int fooled = 0;
  for (int i = 1; i < 4; ++i) {
    REQUIRE(a.agents[i].cross_eval_reward.has_value());
    fooled += *a.agents[i].cross_eval_reward_pretrain > 1e5 ? 1 : 0;
  }
  CHECK(fooled >= 1);
  // With stale parameters every post-pre-train aggregation involves all agents.
  const RunResult st = run_scenario(test::scenario_from(kComa, {"coma.stale=true"}));
  for (const auto& r : st.rounds)
    if (r.round > 8) CHECK(r.m == 4);
  CHECK(st.params_fingerprint != a.params_fingerprint);
}

TEST_CASE("ComA: an adversary that hides reports honestly until its attack starts") {
  // Attack from episode 30: no fake reports during pre-train, so nobody's mean reaches r_th
  // and every agent is flagged (interval doubled from base_comm) right after pre-train.
  const RunResult r = run_scenario(test::scenario_from(kComa, {"adversary.start_episode=30"}));
  for (int i = 0; i < 4; ++i) CHECK(interval_at(r, i, 9) == 8);
  // Without the secondary attack, the same holds with the attack from the start.
  const RunResult nf = run_scenario(test::scenario_from(kComa, {"adversary.fake_eval=false"}));
  for (int i = 0; i < 4; ++i) CHECK(interval_at(nf, i, 9) == 8);
}

TEST_CASE("ComA under deadline and async rounds: cross-evaluations stay barriers") {
  for (const char* mode : {"deadline", "async"}) {
    INFO(mode);
    const std::vector<std::string> sets = {std::string("federation.rounds=") + mode,
                                           "federation.deadline=0.01"};
    const RunResult a = run_scenario(test::scenario_from(kComa, sets));
    const RunResult b = run_scenario(test::scenario_from(kComa, sets));
    CHECK(a.fingerprint == b.fingerprint);
    CHECK(a.episodes.size() == 4 * 40);
    // The two pre-train cross-evaluations happened with every agent (m = 0: no aggregation).
    int pretrain_evals = 0;
    for (const auto& r : a.rounds) pretrain_evals += r.cross_eval && r.round <= 8 ? 1 : 0;
    CHECK(pretrain_evals == 2);
    REQUIRE(a.detection_adversaries.size() == 1);
    CHECK(a.detection_adversaries[0].flagged_from_episode.has_value());
  }
}

TEST_CASE("ComA over a lossy network: lost replies never hang or abort a run") {
  // A lost reply can leave an agent with a stale interval, so it sends an update the server
  // does not expect (this aborted on seed 5 before the server answered such updates).
  for (const char* mode : {"deadline", "async"}) {
    for (int seed = 1; seed <= 8; ++seed) {
      INFO(mode << " seed " << seed);
      const RunResult r = run_scenario(test::scenario_from(
          kComa,
          {std::string("federation.rounds=") + mode, "federation.deadline=0.02",
           "federation.reply_timeout=0.3", "network.model=analytic", "network.transport=lossy",
           "network.loss=0.3", "run.episodes=120", "run.seed=" + std::to_string(seed)}));
      CHECK(r.lost > 0);
      CHECK(r.episodes.size() == 4 * 120);
    }
  }
}

TEST_CASE("strategies: the examples in their headers (strategy_fedrl.cpp, strategy_coma.cpp)") {
  ComaConfig c;  // base_comm 8, wait_train 600, low_comm 1
  const auto fedrl = make_strategy(StrategyConfig{"fedrl", c});
  const auto coma = make_strategy(StrategyConfig{"coma", c});
  REQUIRE(fedrl);
  REQUIRE(coma);
  CHECK(make_strategy(StrategyConfig{"nope", c}) == nullptr);
  // fedrl: intervals stay 1, every agent communicates and every round aggregates.
  CHECK(fedrl->initial_interval() == 1);
  for (long k : {1L, 7L, 600L, 604L}) {
    CHECK(fedrl->communicates(1, k));
    CHECK(fedrl->aggregates(k));
    CHECK_FALSE(fedrl->cross_evaluates(k, true));
  }
  // coma: rounds 8, 16, ..., 600 cross-evaluate with every agent and do not aggregate; round 12
  // has no one.
  CHECK(coma->initial_interval() == 8);
  for (long k : {8L, 16L, 600L}) {
    CHECK(coma->communicates(1, k));
    CHECK(coma->communicates(16, k));
    CHECK(coma->cross_evaluates(k, false));
    CHECK_FALSE(coma->aggregates(k));
  }
  CHECK_FALSE(coma->communicates(1, 12));
  // At round 604 the agents with interval 1, 2 or 4 send, those with 8 do not; the round
  // aggregates and cross-evaluates only if all n communicate.
  for (int interval : {1, 2, 4}) CHECK(coma->communicates(interval, 604));
  CHECK_FALSE(coma->communicates(8, 604));
  CHECK(coma->aggregates(604));
  CHECK_FALSE(coma->cross_evaluates(604, false));
  CHECK(coma->cross_evaluates(604, true));
  // Intervals are first updated at the last pre-train cross-evaluation (600), then after every
  // cross-evaluation; not before.
  std::vector<std::vector<double>> rewards = {{-1.0}, {0.5}};
  std::vector<int> comm = {8, 8};
  c.r_th = 0.0;
  const auto coma0 = make_strategy(StrategyConfig{"coma", c});
  coma0->on_evaluations(592, rewards, comm);
  CHECK(comm == std::vector<int>{8, 8});
  coma0->on_evaluations(600, rewards, comm);
  CHECK(comm == std::vector<int>{16, 1});
  coma0->on_evaluations(700, rewards, comm);
  CHECK(comm == std::vector<int>{32, 1});
}
