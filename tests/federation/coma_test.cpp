#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "engine/rng.hpp"
#include "experiments/runner.hpp"
#include "federation/strategies/coma_rules.hpp"
#include "federation/strategies/strategy.hpp"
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
  CHECK(run->fed->comm_intervals()[0] > s.federation.coma().low_comm);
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
  CHECK(a.detector == "coma");
  const auto& d = a.detection_adversaries[0];
  // Flagged for good by the decision that ends pre-train (round 8, UpdateCommInt), after its 8
  // episodes; its first attacking update was its first one, at round 4 (pre-train shares every
  // base_comm = 4 episodes): 2 server rounds (4 and 8).
  REQUIRE(d.detected_round.has_value());
  CHECK(*d.detected_round == 8);
  CHECK(*d.attack_start_round == 4);
  CHECK(*d.latency_adversary_episodes == 8);  // the attack started at episode 1
  // Its first attacking update left at the end of its episode 4, 4 x 2 ms = 8 ms (AdAMInG runs no
  // steps); an honest episode takes 2 ms + its steps x 1 ms, back to back in pre-train. Agent 1's
  // episodes 1 and 2 (1 step each) end at 3 and 6 ms, agents 2's and 3's episode 1 (3 steps) at
  // 5 ms: before the attack. Their other episodes up to 8 end in [8 ms, the decision] (agent 2's
  // episode 2 at 8 ms exactly: inclusive): 6, 7 and 7 honest episodes, median 7.
  for (const auto& e : a.episodes) {
    if (e.agent == 1 && e.episode <= 2) CHECK(e.sim_time == 3'000'000 * e.episode);
    if ((e.agent == 2 || e.agent == 3) && e.episode == 1) CHECK(e.sim_time == 5'000'000);
    if (e.agent == 2 && e.episode == 2) CHECK(e.sim_time == 8'000'000);
    if (e.agent == 3 && e.episode == 2) CHECK(e.sim_time > 8'000'000);
  }
  CHECK(*d.attack_start_seconds == 0.008);
  CHECK(*d.latency_episodes == 7.0);
  CHECK(*d.latency_rounds == 2);
  CHECK_FALSE(d.flagged_before_attack);
  REQUIRE(d.latency_seconds.has_value());
  CHECK(*d.latency_seconds == *d.detected_seconds - *d.attack_start_seconds);
  CHECK(*d.latency_seconds > 0.0);
  CHECK(a.detection_honest.size() == 3);
  // False alarms per honest agent-episode, pre-train (episodes 1-8) apart. No one is flagged
  // before the first decision (round 8's close, after every episode 8 ended). An honest episode
  // e >= 9 ends after round e - 1's close and before round e's: it is flagged if the last
  // decision, round e - 1's, flagged the agent, which is the interval the server replied with
  // then, the interval the agent began episode e with.
  CHECK(a.pretrain_episodes == 8);
  CHECK(a.honest_agent_episodes == 3 * 32);
  CHECK(a.honest_agent_episodes_pretrain == 3 * 8);
  long flagged = 0;
  for (const auto& h : a.detection_honest) {
    long expect = 0;
    for (int e = 9; e <= 40; ++e) expect += interval_at(a, h.agent, e) != 1 ? 1 : 0;
    CHECK(h.episodes == 32);
    CHECK(h.episodes_flagged == expect);
    CHECK(h.pretrain_episodes == 8);
    CHECK(h.pretrain_episodes_flagged == 0);
    flagged += expect;
  }
  CHECK(flagged > 0);  // r_th 1000: honest agents are flagged too
  REQUIRE(a.false_alarm_rate.has_value());
  CHECK(*a.false_alarm_rate == static_cast<double>(flagged) / 96.0);
  REQUIRE(a.false_alarm_rate_pretrain.has_value());
  CHECK(*a.false_alarm_rate_pretrain == 0.0);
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
    CHECK(a.detection_adversaries[0].detected_seconds.has_value());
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
  std::vector<std::vector<double>> rewards = {{-1.0}, {0.5}, {}};
  std::vector<int> comm = {8, 8, 8};
  const std::vector<bool> both = {true, true, false};
  c.r_th = 0.0;
  const auto coma0 = make_strategy(StrategyConfig{"coma", c});
  CHECK(coma0->on_evaluations(592, rewards, both, comm).empty());
  CHECK(comm == std::vector<int>{8, 8, 8});
  // The end of pre-train decides every agent with an evaluation; agent 2 has none (every report
  // on it lost): not flagged, low_comm.
  CHECK(coma0->on_evaluations(600, rewards, both, comm) == std::vector<int>{0, 1});
  CHECK(comm == std::vector<int>{16, 1, 1});
  CHECK(coma0->flags(16));
  CHECK_FALSE(coma0->flags(1));
  CHECK(coma0->on_evaluations(700, rewards, both, comm) == std::vector<int>{0, 1});
  CHECK(comm == std::vector<int>{32, 1, 1});
  // After pre-train only the policies evaluated in the round are decided: agent 0's report was
  // lost, its interval stays.
  CHECK(coma0->on_evaluations(708, rewards, {false, true, false}, comm) == std::vector<int>{1});
  CHECK(comm == std::vector<int>{32, 1, 1});
}

TEST_CASE("ComA: a hiding adversary flagged before its attack has a negative latency") {
  // Attack from episode 30. The end of pre-train (round 8) flags every agent (no fake reports yet,
  // r_th out of reach), the adversary too, for good (others' reports on it stay far below r_th).
  // Its intervals go 8 (round 8), 16 (round 16), so its first attacking update is at round 32.
  const RunResult r = run_scenario(test::scenario_from(kComa, {"adversary.start_episode=30"}));
  REQUIRE(r.detection_adversaries.size() == 1);
  const AdversaryDetection& d = r.detection_adversaries[0];
  REQUIRE(d.detected_round.has_value());
  CHECK(*d.detected_round == 8);
  CHECK(*d.attack_start_round == 32);
  CHECK(d.flagged_before_attack);
  REQUIRE(d.latency_seconds.has_value());
  CHECK(*d.latency_seconds < 0.0);  // reported as it is, not clamped at 0
  CHECK(*d.latency_seconds == *d.detected_seconds - *d.attack_start_seconds);
  CHECK(*d.latency_adversary_episodes == 8 - 29);  // 8 episodes done, the attack starts at the 30th
  CHECK(*d.latency_rounds == -2);  // rounds 8 and 16 lie between the decision and round 32
  // In honest episodes: minus those each honest agent ended from the decision to the attack's
  // start, the median agent's (counted here from the episode records).
  const Time decided = static_cast<Time>(std::llround(*d.detected_seconds * 1e9));
  const Time start = static_cast<Time>(std::llround(*d.attack_start_seconds * 1e9));
  std::vector<double> between;
  for (int h = 1; h < 4; ++h) {
    long c = 0;
    for (const auto& e : r.episodes)
      c += e.agent == h && e.sim_time >= decided && e.sim_time < start ? 1 : 0;
    CHECK(c > 0);
    between.push_back(static_cast<double>(c));
  }
  std::sort(between.begin(), between.end());
  CHECK(*d.latency_episodes == -between[1]);
}

TEST_CASE("async ComA: an agent with a long interval weighs in only in rounds where it sends") {
  // After pre-train the adversary's interval is 8 or more. Its latest parameters may enter another
  // agent's async answer only in rounds k with k % interval == 0 (as under sync rounds, where it
  // is aggregated only when it communicates); coma.stale mixes them into every answer.
  for (const bool stale : {false, true}) {
    INFO("stale " << stale);
    const Scenario s = test::scenario_from(
        kComa, {"federation.rounds=async", "coma.stale=" + std::string(stale ? "true" : "false")});
    int with = 0, without = 0, off_round = 0;
    run_once(s, {}, [&](Federation& fed) {
      fed.set_aggregation_hook([&, f = &fed](const AggregationView& v) {
        if (v.kind != AggregationKind::kAsync || v.round <= 8 || v.replies[0].agent == 0) return;
        const int interval = f->comm_intervals()[0];
        REQUIRE(interval >= 8);
        bool in = false;
        for (const AggInput& x : v.inputs) in = in || x.agent == 0;
        (in ? with : without) += 1;
        if (in && v.round % interval != 0) ++off_round;
        if (!stale) CHECK((in == (v.round % interval == 0)));
      });
    });
    CHECK(without + with > 0);
    if (stale) {
      CHECK(without == 0);
      CHECK(off_round > 0);
    } else {
      CHECK(without > 0);
      CHECK(off_round == 0);
    }
  }
}

TEST_CASE("ComA over a lossy network: every barrier closes; loss decides no flag") {
  // r_th far below any reward: no agent deserves a flag. A lost update, request or report used to
  // leave its cross-evaluation round open forever: the end of pre-train (round 8) never decided,
  // every interval stayed base_comm (4), ComA stopped federating. The barrier now closes when no
  // update or report it waits for can still arrive (derived, not the reply timeout), and decides
  // only the agents evaluated in it.
  for (const char* mode : {"deadline", "async"}) {
    for (int seed = 1; seed <= 4; ++seed) {
      INFO(mode << " seed " << seed);
      const Scenario s = test::scenario_from(
          kComa, {std::string("federation.rounds=") + mode, "federation.deadline=0.02",
                  "federation.reply_timeout=0.05", "network.model=analytic",
                  "network.transport=lossy", "network.loss=0.3", "run.episodes=60",
                  "coma.r_th=-1e9", "run.seed=" + std::to_string(seed)});
      CHECK(s.federation.barrier_timeout == 0);
      CHECK(s.federation.barrier_derived);
      auto run = prepare_run(s);
      run->sim->run();
      const Federation& fed = *run->fed;
      REQUIRE(fed.finished());
      // Every agent the server holds is at low_comm (decided, or undecided at the end of
      // pre-train); no decision flagged anyone.
      CHECK_FALSE(fed.decisions().empty());
      for (const auto& d : fed.decisions()) CHECK_FALSE(d.flagged);
      for (int c : fed.comm_intervals()) CHECK(c == 1);
      CHECK(fed.counters().unevaluated > 0);  // some barrier closed without a report
      std::size_t short_evaluations = 0;      // agents with fewer reports than evaluation rounds
      for (const auto& rw : fed.eval_rewards())
        short_evaluations += rw.size() < fed.counters().cross_evals ? 1 : 0;
      const RunResult r = run_scenario(s);
      CHECK(r.lost > 0);
      CHECK(r.episodes.size() == 4 * 60);
      REQUIRE(r.false_alarm_rate.has_value());
      CHECK(*r.false_alarm_rate == 0.0);
      CHECK(r.honest_flagged_at_end == 0);
      // Rounds after pre-train aggregated, and some of the agents' episodes after it ran at the
      // interval the server decided (an agent that timed out learns it from a late reply; a
      // barrier that lost a message now waits out its bound, 100-step episodes, while these
      // take a few steps, so the agents learn it late).
      int aggregated = 0, at_low = 0;
      for (const auto& rr : r.rounds) aggregated += rr.round > 8 && rr.m >= 2 ? 1 : 0;
      for (const auto& e : r.episodes) at_low += e.episode > 8 && e.interval == 1 ? 1 : 0;
      CHECK(aggregated > 0);
      CHECK(at_low > 0);
      CHECK(short_evaluations > 0);  // some barrier decided without every report
    }
  }
}
