// Properties of the federation inside real runs: what an adversary changes and what it cannot,
// the server's averaged parameters against sums done here, and the numbers of answers of a
// schedule worked out by hand.
#include "federation/federation.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "agents/episode.hpp"
#include "agents/learner.hpp"
#include "agents/policies.hpp"
#include "engine/simulation.hpp"
#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
#include "scenarios/scenario.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
// 4 GridWorld agents that learn (normalised returns), FedRL under sync.
const char* kFed =
    "[run]\nepisodes = 40\neval_episodes = 5\n"
    "[federation]\nn_agents = 4\nalpha_t = 10\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\"]\n"
    "[learner]\nlr = 0.5\nnormalize_returns = true\n";

bool same_record(const EpisodeRecord& a, const EpisodeRecord& b) {
  return a.episode == b.episode && a.agent == b.agent && a.total_reward == b.total_reward &&
         a.steps == b.steps && a.win == b.win && a.sim_time == b.sim_time &&
         a.interval == b.interval;
}

std::map<std::pair<int, int>, EpisodeRecord> by_agent_episode(const RunResult& r) {
  std::map<std::pair<int, int>, EpisodeRecord> m;
  for (const auto& e : r.episodes) m.emplace(std::make_pair(e.agent, e.episode), e);
  return m;
}

double max_abs(const Params& a) { return a.size() == 0 ? 0.0 : a.cwiseAbs().maxCoeff(); }

// The parameters of agent i of s trained alone, as an OppositeGoal adversary trains: REINFORCE on
// its own maze under the opposite objective, from the initial parameters, with its own stream.
Params lone_opposite_goal(const Scenario& s, int i) {
  auto env = s.task->make(i);
  auto policy = make_policy(s.params, *env);
  env->set_objective(Objective::kOpposite);
  Learner learner(s.federation.learner);
  Rng rng = Rng::stream(s.seed, static_cast<std::uint64_t>(i), "episodes");
  for (int e = 0; e < s.episodes; ++e) {
    Trajectory traj;
    run_episode(*env, *policy, rng, false, s.max_steps(), &traj);
    learner.update(*policy, traj);
  }
  return policy->params();
}
}  // namespace

TEST_CASE(
    "an adversary changes no one's draws: before its attack starts the run is the honest one") {
  // Every agent draws from its own streams (seed, agent, purpose), so adding an adversary that
  // attacks from episode 15 leaves episodes 1..15 of every honest agent, and 1..14 of its own (it
  // is honest until then), exactly as in the run without it. Its share of round 15 enters the
  // replies that start episode 16: from there on the honest agents' episodes differ.
  const int start = 15;
  const RunResult honest = run_once(test::scenario_from(kFed));
  for (const std::string attack : {"random", "adaming", "opposite_goal"}) {
    INFO(attack);
    const RunResult attacked =
        run_once(test::scenario_from(kFed, {"adversary.agents=[1]", "adversary.attack=" + attack,
                                            "adversary.start_episode=" + std::to_string(start)}));
    const auto h = by_agent_episode(honest), a = by_agent_episode(attacked);
    REQUIRE(h.size() == 160);
    REQUIRE(a.size() == 160);
    int before = 0, after_differ = 0;
    for (const auto& [key, rec] : h) {
      const EpisodeRecord& other = a.at(key);
      if (key.second < start || (key.second == start && key.first != 1)) {
        CHECK(same_record(rec, other));
        ++before;
      } else if (key.first != 1 && !same_record(rec, other)) {
        ++after_differ;
      }
    }
    CHECK(before == 4 * start - 1);
    CHECK(after_differ > 0);
  }
}

TEST_CASE("OppositeGoal in a federation: trains alone on its opposite objective, ignores theta+") {
  // The adversary's parameters after the run are those of a lone REINFORCE learner on its own
  // maze under the opposite objective with its own stream: nothing the server sent entered them.
  // And the other agents' mazes (so their updates and the replies) change nothing of it.
  const std::vector<std::string> adv = {"adversary.agents=[0]", "adversary.attack=opposite_goal"};
  const Scenario s = test::scenario_from(kFed, adv);
  auto run = prepare_run(s);
  run->sim->run();
  REQUIRE(run->fed->finished());
  const Params fed_theta = run->fed->params(0);

  const Params initial = make_policy(s.params, *s.task->make(0))->params();
  const Params alone = lone_opposite_goal(s, 0);
  CHECK(max_abs(alone - initial) > 0.1);  // it did learn something
  CHECK(fed_theta == alone);              // bit for bit

  Scenario other = test::scenario_from(
      kFed, {adv[0], adv[1], "env.mazes=[\"maze00\", \"maze05\", \"maze06\", \"maze07\"]"});
  auto run2 = prepare_run(other);
  run2->sim->run();
  CHECK(run2->fed->params(0) == fed_theta);
  CHECK(run2->fed->params(1) != run->fed->params(1));
  // The honest agents did receive its share: they differ from a run without it.
  auto plain = prepare_run(test::scenario_from(kFed));
  plain->sim->run();
  CHECK(plain->fed->params(1) != run->fed->params(1));
}

TEST_CASE("several adversaries at once: each follows its own attack, the metrics the honest") {
  // Agent 0 Random (runs no episode while attacking), agent 2 OppositeGoal (trains alone);
  // agents 1 and 3 honest.
  const Scenario s = test::scenario_from(
      kFed, {"adversary.agents=[0, 2]", "adversary.attack=[\"random\", \"opposite_goal\"]",
             "adversary.lambda=[2, 1]"});
  RunResult r;
  std::set<int> entered;  // adversaries whose updates entered an aggregation
  auto run = prepare_run(s);
  run->fed->set_aggregation_hook([&](const AggregationView& v) {
    for (const AggInput& x : v.inputs)
      if (x.agent == 0 || x.agent == 2) entered.insert(x.agent);
  });
  run->sim->run();
  REQUIRE(run->fed->finished());
  CHECK(run->fed->is_adversary(0));
  CHECK_FALSE(run->fed->is_adversary(1));
  CHECK(run->fed->is_adversary(2));
  CHECK(run->fed->params(2) == lone_opposite_goal(s, 2));
  for (const auto& e : run->fed->episodes())
    if (e.agent == 0) CHECK(e.steps == 0);
  CHECK(entered == std::set<int>{0, 2});
  // The run's figures: roles per agent, win ratios over the honest agents only.
  r = run_once(s);
  REQUIRE(r.agents.size() == 4);
  CHECK(r.agents[0].role == "adversary:random");
  CHECK(r.agents[1].role == "honest");
  CHECK(r.agents[2].role == "adversary:opposite_goal");
  CHECK(r.agents[3].role == "honest");
  CHECK(r.win_ratio == (r.agents[1].win_ratio + r.agents[3].win_ratio) / 2);
  CHECK(r.train_win_ratio == (r.agents[1].train_win_ratio + r.agents[3].train_win_ratio) / 2);
  // Each adversary matters: dropping either one changes the honest agents' parameters.
  const RunResult only0 = run_once(test::scenario_from(
      kFed, {"adversary.agents=[0]", "adversary.attack=random", "adversary.lambda=2"}));
  const RunResult only2 = run_once(
      test::scenario_from(kFed, {"adversary.agents=[2]", "adversary.attack=opposite_goal"}));
  CHECK(only0.params_fingerprint != r.params_fingerprint);
  CHECK(only2.params_fingerprint != r.params_fingerprint);
}

namespace {
// ComA with a short pre-train after which agents 0, 1 and 4 keep interval 1 and agents 2 and 3 are
// flagged (8, 16, 32): rounds with 3 of the 5 agents, and every 8th, 16th... with all of them.
const char* kComa =
    "[run]\nepisodes = 100\neval_episodes = 5\n"
    "[federation]\nn_agents = 5\nstrategy = \"coma\"\nalpha_schedule = \"constant\"\n"
    "[coma]\nwait_train = 40\nbase_comm = 4\nr_th = -0.95\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\", \"maze04\"]\n"
    "[learner]\nlr = 0.5\nnormalize_returns = true\n";

struct ComaRounds {
  int rounds = 0, partial = 0, stale_inputs = 0, stale_checked = 0;
};

// Checks every ComA aggregation of the run: each reply is alpha x_i + (1 - alpha)/(m - 1) times
// the sum of the other inputs, summed here input by input; with the constant schedule alpha = 1/m
// and that is the mean of the m inputs, the same for every participant. Only participants are
// answered; with coma.stale the inputs are every agent the server holds parameters of, a
// non-participant's being the latest update it received from that agent.
ComaRounds check_coma(const std::vector<std::string>& sets) {
  const Scenario s = test::scenario_from(kComa, sets);
  const bool constant = s.federation.alpha_schedule == "constant";
  ComaRounds out;
  // Every participant's theta^- as it entered, per agent; and the non-participants' inputs of
  // agents already seen as participants (before that, their latest update is a pre-train one,
  // which no aggregation shows).
  std::map<int, std::vector<Params>> sent;
  std::vector<std::pair<int, Params>> stale;
  run_once(s, {}, [&](Federation& fed) {
    fed.set_aggregation_hook([&, n = fed.num_agents()](const AggregationView& v) {
      CHECK(v.kind == AggregationKind::kRound);
      ++out.rounds;
      const int m = static_cast<int>(v.inputs.size());
      std::set<int> replied;
      for (const Reply& r : v.replies) replied.insert(r.agent);
      out.partial += static_cast<int>(replied.size()) < n ? 1 : 0;
      for (const AggInput& x : v.inputs) {
        if (replied.count(x.agent) == 1) continue;
        // A non-participant: only with coma.stale.
        CHECK(s.federation.coma().stale);
        ++out.stale_inputs;
        if (sent.count(x.agent) == 1) stale.emplace_back(x.agent, *x.theta);
      }
      for (const AggInput& x : v.inputs)
        if (replied.count(x.agent) == 1) sent[x.agent].push_back(*x.theta);
      CHECK(m == (s.federation.coma().stale ? n : static_cast<int>(replied.size())));
      Params mean = Params::Zero(v.inputs.front().theta->size());
      for (const AggInput& x : v.inputs) mean += *x.theta / m;
      for (const Reply& r : v.replies) {
        INFO("round " << v.round << ", agent " << r.agent << ", m = " << m);
        const double alpha = r.weights.alpha;
        CHECK(r.weights.m == m);
        CHECK(r.weights.beta == doctest::Approx((1 - alpha) / (m - 1)).epsilon(1e-15));
        const Params* own = nullptr;
        Params others = Params::Zero(mean.size());
        for (const AggInput& x : v.inputs) {
          if (x.agent == r.agent)
            own = x.theta;
          else
            others += *x.theta;
        }
        REQUIRE(own != nullptr);
        const Params want = alpha * *own + (1 - alpha) / (m - 1) * others;
        CHECK(max_abs(r.theta - want) <= 1e-12 * (1 + max_abs(want)));
        CHECK(max_abs(r.theta - *own) > 0.0);  // it is not the agent's own
        if (constant) {
          CHECK(alpha == doctest::Approx(1.0 / m).epsilon(1e-15));
          CHECK(max_abs(r.theta - mean) <= 1e-12 * (1 + max_abs(mean)));
        }
      }
    });
  });
  // A non-participant entered with the latest update the server received from it: one it sent
  // as a participant of some round (an earlier one, or a later one when it ran ahead of the
  // others), never its reply or anything else.
  for (const auto& [agent, theta] : stale) {
    const auto& mine = sent.at(agent);
    CHECK(std::find(mine.begin(), mine.end(), theta) != mine.end());
    ++out.stale_checked;
  }
  return out;
}
}  // namespace

TEST_CASE("ComA: every reply is the smoothing average of the round's inputs, summed here") {
  const ComaRounds plain = check_coma({});
  CHECK(plain.rounds >= 60);  // rounds 41..100
  CHECK(plain.partial > 0);
  CHECK(plain.stale_inputs == 0);
  // The linear schedule: alpha from 1 towards 1/m, the same sums.
  CHECK(check_coma({"federation.alpha_schedule=linear", "federation.alpha_t=100"}).partial > 0);
  // coma.stale: the agents that did not communicate enter with their latest parameters.
  const ComaRounds stale = check_coma({"coma.stale=true"});
  CHECK(stale.rounds >= 60);
  CHECK(stale.partial > 0);
  CHECK(stale.stale_inputs > 0);
  CHECK(stale.stale_checked > 0);
}

namespace {
// A schedule worked out by hand: no step time, each episode lasts its update time, agent 0 a
// hundred times slower than the others, an ideal network (no delay) and 10 episodes.
const char* kHand =
    "[run]\nepisodes = 10\neval_episodes = 2\n"
    "[federation]\nn_agents = 4\nalpha_t = 10\ndeadline = 0.1\naggregation_time = 0\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\"]\n"
    "[timing]\nstep_time = 0\nupdate_time = [1.0, 0.01, 0.01, 0.01]\n"
    "[network]\nmodel = \"ideal\"\n";

std::map<int, int> count_m(const RunResult& r) {
  std::map<int, int> c;
  for (const auto& rr : r.rounds) ++c[rr.m];
  return c;
}
}  // namespace

TEST_CASE("deadline and async: the numbers of answers of a schedule worked out by hand") {
  // Deadline 0.1 s. Round k opens when the fast agents' updates arrive (0.01 s after the round
  // before closed) and closes 0.1 s later with the 3 of them: rounds close at 0.11, 0.22, ...,
  // 1.10 s. Agent 0's update k arrives at k s, after round k closed: all 10 are late, each
  // answered at once over agent 0 and that round's 3 participants (m = 4).
  std::map<std::pair<AggregationKind, int>, int> kinds;  // (kind, m) -> aggregations
  const RunResult d =
      run_once(test::scenario_from(kHand, {"federation.rounds=deadline"}), {}, [&](Federation& f) {
        f.set_aggregation_hook([&](const AggregationView& v) {
          ++kinds[{v.kind, static_cast<int>(v.inputs.size())}];
          CHECK(v.replies.size() == (v.kind == AggregationKind::kLate ? 1u : 3u));
        });
      });
  CHECK(d.late_updates == 10);
  CHECK(d.aggregated_replies == 40);
  CHECK(kinds == std::map<std::pair<AggregationKind, int>, int>{{{AggregationKind::kRound, 3}, 10},
                                                                {{AggregationKind::kLate, 4}, 10}});
  CHECK(count_m(d) == std::map<int, int>{{3, 10}});  // the round log holds the closed rounds
  CHECK(d.sim_time_seconds == doctest::Approx(10.0));
  CHECK(d.rounds.at(0).closed == from_seconds(0.11));
  CHECK(d.rounds.at(9).closed == from_seconds(1.10));
  // Async: every update answered at once over what the server holds. At 0.01 s the fast agents
  // 1, 2, 3 arrive in that order: m = 1, 2, 3; their other 27 updates (to 0.10 s) m = 3; agent
  // 0's 10 updates (1, 2, ..., 10 s) m = 4.
  const RunResult a = run_scenario(test::scenario_from(kHand, {"federation.rounds=async"}));
  CHECK(a.late_updates == 0);
  CHECK(a.aggregated_replies == 40);
  CHECK(count_m(a) == std::map<int, int>{{1, 1}, {2, 1}, {3, 28}, {4, 10}});
  CHECK(a.sim_time_seconds == doctest::Approx(10.0));
  CHECK(a.agents.at(1).mean_cycle_seconds == doctest::Approx(0.01));
  CHECK(a.agents.at(0).mean_cycle_seconds == doctest::Approx(1.0));
}

TEST_CASE("Adam's moments carry across rounds: the second step of a coordinate not trained again") {
  // Each agent's learner keeps m, v and t when theta^+ replaces its parameters. Episode 1 is
  // Adam's first step; a coordinate it moved (g1 != 0) that episode 2 does not train (g2 = 0)
  // still moves in episode 2, by momentum alone: m = b1 (1 - b1) g1, v = b2 (1 - b2) g1^2, with
  // the bias corrections 1 - b1^2 and 1 - b2^2 the step is
  // lr (b1 / (1 + b1)) / sqrt(b2 / (1 + b2)) sign(g1) = 0.670059 lr sign(g1) (b1 0.9, b2 0.999).
  // Were the state reset with each reply, that coordinate would not move.
  const Scenario s = test::scenario_from(kFed, {"run.episodes=3"});
  const double lr = s.federation.learner.learning_rate;
  const double b1 = s.federation.learner.adam_beta1, b2 = s.federation.learner.adam_beta2;
  const double momentum = lr * (b1 / (1 + b1)) / std::sqrt(b2 / (1 + b2));
  CHECK(momentum / lr == doctest::Approx(0.670059).epsilon(1e-6));
  std::map<long, std::map<int, Params>> sent, received;
  run_once(s, {}, [&](Federation& fed) {
    fed.set_aggregation_hook([&](const AggregationView& v) {
      for (const AggInput& x : v.inputs) sent[v.round][x.agent] = *x.theta;
      for (const Reply& r : v.replies) received[v.round][r.agent] = r.theta;
    });
  });
  auto env = s.task->make(0);
  const Params initial = make_policy(s.params, *env)->params();
  int by_momentum = 0;
  for (int i = 0; i < 4; ++i) {
    INFO("agent " << i);
    const Params d1 = sent.at(1).at(i) - initial;
    const Params d2 = sent.at(2).at(i) - received.at(1).at(i);
    int trained = 0;
    for (Eigen::Index j = 0; j < d1.size(); ++j) {
      if (d1[j] == 0.0) continue;
      ++trained;
      CHECK(d2[j] != 0.0);  // momentum moves every coordinate episode 1 trained
      const double want = d1[j] > 0 ? momentum : -momentum;
      if (std::abs(d2[j] - want) < 1e-6 * lr) ++by_momentum;
    }
    CHECK(trained > 0);
  }
  CHECK(by_momentum > 0);
}

TEST_CASE("what outgrows the doubles is named; a finite run names nothing") {
  const RunResult ok = run_once(test::scenario_from(kFed, {"run.episodes=5"}));
  CHECK(ok.non_finite_agents.empty());
  CHECK_FALSE(ok.consensus_overflow_round.has_value());
  CHECK(std::isfinite(ok.consensus_std));
  // Adam at lr 1e300: every coordinate an episode trains moves by 1e300, the parameters stay
  // finite (under 2e308 in 5 episodes) but their squares do not: the consensus norm is inf from
  // the first round close on.
  const RunResult adam =
      run_once(test::scenario_from(kFed, {"run.episodes=5", "learner.lr=1e300"}));
  CHECK(adam.non_finite_agents.empty());
  REQUIRE(adam.consensus_overflow_round.has_value());
  CHECK(*adam.consensus_overflow_round == 1);
  CHECK(*adam.consensus_overflow_seconds == to_seconds(adam.rounds.at(0).closed));
  // A Random adversary at lambda 1e300: its share is 1e300 ||mu||, the honest replies are of that
  // order, its next share overflows to inf, and alpha x + beta (S - x) with x and S inf is NaN:
  // every agent ends with non-finite parameters (the adversary's from its last reply).
  const RunResult rnd =
      run_once(test::scenario_from(kFed, {"run.episodes=5", "adversary.agents=[0]",
                                          "adversary.attack=random", "adversary.lambda=1e300"}));
  CHECK(rnd.non_finite_agents == std::vector<int>{0, 1, 2, 3});
  REQUIRE(rnd.consensus_overflow_round.has_value());
  // The tabular policy disagreement stays defined (softmax of a NaN row is uniform).
  REQUIRE(rnd.policy_disagreement.has_value());
  CHECK(std::isfinite(*rnd.policy_disagreement));
}

// The agents' episodes of a round run as deferred work on the simulation's workers
// (Federation::begin_episode): no result may depend on how many there are. Batches of more than
// 32 episodes are split over the threads, hence 40 agents; the scenarios cover sync, deadline
// and async rounds, stragglers, reply timeouts, cross-evaluation barriers, availability traces,
// adversaries that train and omniscient ones, and a detector. Each is also pinned to the
// fingerprint the code gave before the deferral, when every episode ran in place.
TEST_CASE("a run's results do not depend on the number of threads") {
  const std::string dir = std::string(FEDRL_SOURCE_DIR) + "/scenarios/";
  const std::vector<std::string> common = {"run.episodes=14", "run.eval_episodes=2",
                                           "run.baseline=false", "federation.n_agents=40"};
  // Per-agent lists of 40: every fourth agent slow.
  const auto per_agent = [](const std::string& key, const std::string& slow,
                            const std::string& fast) {
    std::string v = key + "=[";
    for (int i = 0; i < 40; ++i) v += (i > 0 ? ", " : "") + (i % 4 == 0 ? slow : fast);
    return v + "]";
  };
  struct Case {
    std::string file;
    std::vector<std::string> sets;
    // The fingerprint of the run by the code before episodes were deferred (each ran in place,
    // inside the handler that began it), from `fedrl run FILE --set ...` with these keys.
    std::string sequential;
  };
  const std::vector<Case> cases = {
      {"paper/gridworld-opposite.toml", {}, "1c3f2e63506ee8ead5104e842fdbc9f2"},
      {"paper/gridworld-coma-adaming.toml",
       {"coma.wait_train=4", "coma.base_comm=2"},
       "1abaef655f31873bcde7146a93df0c38"},
      {"examples/straggler-deadline.toml",
       {per_agent("timing.step_time", "0.002", "0.0002"),
        per_agent("timing.update_time", "0.2", "0.02")},
       "5a80b91638fda8f50af81e3647e20447"},
      {"examples/async-attacker.toml",
       {per_agent("network.latency", "\"0.001\"", "\"0.01\""),
        per_agent("network.bandwidth", "\"1.25e8\"", "\"1.25e7\"")},
       "180e7b5e9daa0380f824152b0bdfca78"},
      {"examples/traced-sync.toml",
       {"coma.wait_train=4", "coma.base_comm=2"},
       "72c373e100e75a0837727a25640c7d4d"},
      {"examples/outage.toml",
       {"federation.reply_timeout=0.004", "network.outages=[\"agent:3@0.01-0.05\"]"},
       "941586e8eee27e30af7253ae721a9278"},
      {"detection/gridworld-cusum.toml", {}, "413c0f0a86db34f56e39b9755221903e"},
  };
  for (const auto& [file, sets, sequential] : cases) {
    CAPTURE(file);
    std::vector<std::string> all = common;
    all.insert(all.end(), sets.begin(), sets.end());
    Scenario s = load_scenario(dir + file, all);
    s.threads = 1;
    const RunResult one = run_once(s);
    CHECK(one.fingerprint == sequential);
    // What the case is there for happens in it.
    if (file.find("deadline") != std::string::npos) CHECK(one.late_updates > 0);
    if (file.find("coma") != std::string::npos || file.find("traced") != std::string::npos)
      CHECK(one.cross_evals > 0);
    if (file.find("outage") != std::string::npos) CHECK(one.reply_timeouts > 0);
    if (file.find("cusum") != std::string::npos) CHECK(one.decisions > 0);
    for (int threads : {2, 3}) {
      CAPTURE(threads);
      s.threads = threads;
      const RunResult r = run_once(s);
      CHECK(r.fingerprint == one.fingerprint);
      CHECK(r.params_fingerprint == one.params_fingerprint);
      CHECK(r.events == one.events);
    }
  }
}

TEST_CASE("an episode's end keeps its place among events at its time") {
  // Agent 0's first episode (no steps, 0.5 s of update time) ends at 0.5 s, the moment agent 1,
  // offline until then, begins its first. Agent 0's end event was due when its episode began (at
  // time 0, before agent 1 found itself offline and waited), so it runs first, as when episodes
  // ran in place; its deferred episode puts it in the place reserved then (schedule_reserved).
  test::TempDir dir;
  dir.file("avail.csv", "client_id,offline_from_s,offline_to_s\nc0,1000,1001\nc1,0,0.5\n");
  const std::string path =
      dir.file("s.toml",
               "[run]\nepisodes = 2\neval_episodes = 0\nevents = true\n"
               "[federation]\nn_agents = 2\n"
               "[timing]\nstep_time = 0\nupdate_time = 0.5\n"
               "[network]\nmodel = \"analytic\"\navailability_trace = \"avail.csv\"\n");
  const RunResult r = run_once(load_scenario(path, {}));
  std::istringstream csv(events_csv(r));
  std::string line;
  std::vector<std::string> at_half;  // "kind entity" of the rows at 0.5 s
  while (std::getline(csv, line)) {
    if (line.rfind("500000000,", 0) != 0) continue;
    std::istringstream row(line);
    std::string time, kind, entity;
    std::getline(row, time, ',');
    std::getline(row, kind, ',');
    std::getline(row, entity, ',');
    at_half.push_back(kind + " " + entity);
  }
  // Agent 0's end (and the update it sends), then agent 1's beginning.
  CHECK(at_half == std::vector<std::string>{"episode_end 0", "send 0", "episode_begin 1"});
}
