// One conformance suite over every registered strategy x aggregator (STYLE lesson 2): whatever the
// server's rule, a run is deterministic, aggregates only updates that arrived (a silent agent
// never enters as zeros), replies only to the round's participants, works under sync, deadline
// and async rounds, and an honest-only run learns. And every aggregator is invariant to the order
// of its inputs (each claims it: it sorts them by agent id). And every detector, with every
// response, strategy and round mode: a flagged update never enters an aggregate under exclude
// (only its own reply), a flagged agent's interval is raised under interval, replies go to
// participants only, the run completes and is deterministic.
#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>

#include "engine/rng.hpp"
#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "federation/detectors/detector.hpp"
#include "federation/federation.hpp"
#include "federation/strategies/strategy.hpp"
#include "network/network_model.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
// 7 honest GridWorld agents, normalised returns at lr 0.5 (every rule learns here in 200
// episodes); ComA with a short pre-train and r_th -0.9 (some honest agents get flagged, so
// rounds without every agent occur).
const char* kBase =
    "[run]\nepisodes = 200\neval_episodes = 50\nevents = true\n"
    "[federation]\nn_agents = 7\nalpha_t = 10\ndeadline = 0.02\n"
    "[coma]\nwait_train = 40\nr_th = -0.9\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\", \"maze04\", \"maze05\", "
    "\"maze06\"]\n"
    "[learner]\nlr = 0.5\nnormalize_returns = true\n"
    "[network]\nmodel = \"analytic\"\nlatency = [\"0.002\"]\n";

// Agent 6's updates do not arrive (lossy transport; agents start from 0.5, so no update that
// arrived is a zero vector). FedRL: its uplink is down for the whole run. ComA waits for every
// agent in a cross-evaluation round (a barrier), and with every honest agent at interval 1 every
// round after pre-train is one: agent 6 loses 30% of its messages instead (a round that lost one
// stalls and its agents go on alone after their reply timeout).
std::vector<std::string> silent_agent(const std::string& strategy) {
  std::vector<std::string> sets = {"network.transport=lossy", "federation.reply_timeout=0.5",
                                   "run.episodes=60", "federation.init_value=0.5"};
  if (strategy == "coma")
    sets.push_back("network.loss=[0, 0, 0, 0, 0, 0, 0.3]");
  else
    sets.push_back("network.outages=[\"uplink:6@0-1e9\"]");
  return sets;
}

struct Observed {
  std::vector<std::pair<AggregationKind, long>> events;
  std::vector<std::set<int>> inputs, replied;
  bool zeros_would_change = false;  // filling the silent agent with zeros alters some reply
  bool zero_input = false;          // some input was the zero vector
  int partial_rounds = 0;           // closed rounds that replied to fewer than n agents
};

// Runs s, recording every aggregation.
RunResult observed_run(const Scenario& s, Observed& obs, int silent = -1) {
  return run_once(s, {}, [&](Federation& fed) {
    fed.set_aggregation_hook([&, n = fed.num_agents(),
                              agg = &fed.aggregator()](const AggregationView& v) {
      obs.events.emplace_back(v.kind, v.round);
      std::set<int> in, out;
      for (const AggInput& x : v.inputs) in.insert(x.agent);
      for (const Reply& r : v.replies) out.insert(r.agent);
      obs.inputs.push_back(in);
      for (const AggInput& x : v.inputs) obs.zero_input |= x.theta->cwiseAbs().maxCoeff() == 0.0;
      obs.replied.push_back(out);
      if (v.kind == AggregationKind::kRound && static_cast<int>(out.size()) < n)
        ++obs.partial_rounds;
      if (silent >= 0 && !obs.zeros_would_change && in.count(silent) == 0 && !v.replies.empty()) {
        // The same aggregation with a zero vector for the silent agent: a different answer?
        const Params zero = Params::Zero(v.inputs.front().theta->size());
        AggInputs with = v.inputs;
        with.push_back(AggInput{silent, &zero});
        const SmoothingWeights w = smoothing_weights("linear", v.round, 10, with.size());
        const SmoothingWeights w0 = smoothing_weights("linear", v.round, 10, v.inputs.size());
        const int target = v.replies.front().agent;
        const Params a = agg->replies(v.inputs, w0, {target}).front().theta;
        const Params b = agg->replies(with, w, {target}).front().theta;
        obs.zeros_would_change = a != b;
      }
    });
  });
}

// From the event trace: every agent received at most one reply per update of its that reached
// the server (exactly one under sync, where nothing is lost).
void check_messages(const RunResult& r, int n, bool exact) {
  REQUIRE(!events_csv(r).empty());
  std::vector<long> updates(n, 0), replies(n, 0);
  std::istringstream csv(events_csv(r));
  std::string line;
  std::getline(csv, line);  // time_ns,kind,entity,a,b
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::istringstream row(line);
    for (std::string x; std::getline(row, x, ',');) f.push_back(x);
    if (f.size() != 5 || f[1] != "receive") continue;
    const int entity = std::stoi(f[2]), src = std::stoi(f[3]), kind = std::stoi(f[4]);
    if (entity == kServerNode && kind == 1) ++updates[src];  // an update reached the server
    if (entity >= 0 && kind == 2) ++replies[entity];         // a reply reached agent `entity`
  }
  for (int i = 0; i < n; ++i) {
    INFO("agent " << i);
    CHECK(replies[i] <= updates[i]);
    if (exact) CHECK(replies[i] == updates[i]);
  }
}

// Every reply went to an agent that communicated in that round, at most once per round.
void check_participants(const Strategy& strategy, const RunResult& r, const Observed& obs) {
  std::map<std::pair<int, int>, int> interval;  // (agent, episode) -> interval
  for (const auto& e : r.episodes) interval[{e.agent, e.episode}] = e.interval;
  std::set<std::pair<int, long>> answered;
  for (std::size_t t = 0; t < obs.events.size(); ++t) {
    const long k = obs.events[t].second;
    for (int i : obs.replied[t]) {
      INFO("round " << k << ", agent " << i);
      REQUIRE(interval.count({i, static_cast<int>(k)}) == 1);
      CHECK(strategy.communicates(interval.at({i, static_cast<int>(k)}), k));
      CHECK(answered.insert({i, k}).second);
      CHECK(obs.inputs[t].count(i) == 1);
    }
  }
}
}  // namespace

TEST_CASE("conformance: every strategy x aggregator") {
  // A uniform policy's win ratio in these mazes (no learning at all).
  const double uniform = run_once(test::scenario_from(kBase, {"learner.lr=0"})).win_ratio;
  CHECK(uniform < 0.01);
  for (const std::string& strategy : strategy_names()) {
    for (const std::string& aggregator : aggregator_names()) {
      const std::vector<std::string> rule = {"federation.strategy=" + strategy,
                                             "defense.aggregator=" + aggregator};
      INFO(strategy << " x " << aggregator);
      const Scenario sync = test::scenario_from(kBase, rule);
      const auto strat = make_strategy(StrategyConfig{strategy, sync.federation.coma()});
      // sync: learns, replies only to participants; deterministic (checked on a shorter run).
      Observed o1, o2, o3;
      const RunResult a = observed_run(sync, o1);
      CHECK(a.win_ratio > std::max(0.1, 10 * uniform));
      const Scenario short_sync = test::scenario_from(kBase, {rule[0], rule[1], "run.episodes=60"});
      CHECK(observed_run(short_sync, o2).fingerprint == observed_run(short_sync, o3).fingerprint);
      check_participants(*strat, a, o1);
      check_messages(a, 7, true);
      CHECK(!o1.events.empty());
      if (strategy == "coma") CHECK(o1.partial_rounds > 0);
      // deadline and async, with agent 6's updates lost: what did not arrive never enters an
      // aggregate (no zero vector enters; FedRL: agent 6 never does, and zeros in its place would
      // have changed an answer); replies go to participants only; the runs are deterministic and
      // complete; both scopes.
      for (const char* rounds : {"deadline", "async"}) {
        for (const char* scope : {"others", "all"}) {
          INFO(rounds << ", scope " << scope);
          std::vector<std::string> sets = rule;
          const auto silent = silent_agent(strategy);
          sets.insert(sets.end(), silent.begin(), silent.end());
          sets.push_back(std::string("federation.rounds=") + rounds);
          sets.push_back(std::string("defense.scope=") + scope);
          const Scenario s = test::scenario_from(kBase, sets);
          Observed p1, p2;
          const RunResult c = observed_run(s, p1, 6);
          if (std::string(scope) == "others")
            CHECK(observed_run(s, p2, 6).fingerprint == c.fingerprint);
          CHECK(c.episodes.size() == 7u * 60u);
          CHECK(c.lost > 0);
          REQUIRE(!p1.events.empty());
          CHECK(!p1.zero_input);
          if (strategy == "fedrl") {
            for (const auto& in : p1.inputs) CHECK(in.count(6) == 0);
            CHECK(p1.zeros_would_change);
          }
          check_participants(*strat, c, p1);
          check_messages(c, 7, false);
        }
      }
    }
  }
}

TEST_CASE("conformance: every aggregator is invariant to the order of its inputs") {
  Rng rng(21);
  const int m = 9;
  std::vector<Params> x(m, Params(6));
  for (auto& v : x)
    for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = rng.normal(0.0, 2.0);
  AggInputs in;
  for (int i = 0; i < m; ++i) in.push_back(AggInput{3 * i + 1, &x[i]});
  std::vector<int> targets;
  for (const AggInput& a : in) targets.push_back(a.agent);
  const SmoothingWeights w = smoothing_weights("linear", 4, 10, m);
  for (const std::string& name : aggregator_names()) {
    for (const char* scope : {"others", "all"}) {
      INFO(name << ", scope " << scope);
      AggregatorConfig c;
      c.name = name;
      c.scope = scope;
      const auto agg = make_aggregator(c);
      REQUIRE(agg);
      const std::vector<Reply> base = agg->replies(in, w, targets);
      for (int t = 0; t < 5; ++t) {
        AggInputs shuffled = in;
        for (int i = m - 1; i > 0; --i) std::swap(shuffled[i], shuffled[rng.uniform_int(i + 1)]);
        std::vector<int> tg = targets;
        std::reverse(tg.begin(), tg.end());
        const std::vector<Reply> again = agg->replies(shuffled, w, tg);
        for (const Reply& r : again) {
          const auto it = std::find_if(base.begin(), base.end(),
                                       [&](const Reply& b) { return b.agent == r.agent; });
          REQUIRE(it != base.end());
          CHECK(r.theta == it->theta);  // bit for bit
        }
        // The one-reply form (async) gives the same answer up to rounding.
        const Reply one = agg->reply(shuffled, w, targets[2]);
        CHECK((one.theta - base[2].theta).cwiseAbs().maxCoeff() < 1e-12);
      }
    }
  }
}

TEST_CASE(
    "conformance: every aggregator's leave-one-out replies are the rule on each reduced set") {
  // Scope others computes R_i for all participants at once (rules share work between them); it
  // must equal the rule applied to the inputs without i, bit for bit. Normal draws, small
  // integers (ties in values, distances and scores), and coordinates on which all inputs agree,
  // or all but input 0, or all but input 3 (as unvisited states do in tabular policies).
  Rng rng(5);
  for (int m : {2, 3, 11}) {
    for (int kind = 0; kind < 3; ++kind) {
      std::vector<Params> x(m, Params(7));
      for (auto& v : x)
        for (Eigen::Index i = 0; i < v.size(); ++i)
          v[i] = kind == 0 ? rng.normal(0.0, 3.0) : static_cast<double>(rng.uniform_int(3));
      if (kind == 2)
        for (int j = 0; j < m; ++j) {
          x[j][0] = 1.5;
          x[j][1] = j == 0 ? 4.0 : 2.0;
          x[j][2] = j == 3 ? -1.0 : 0.5;
        }
      AggInputs in;
      std::vector<std::size_t> all;
      for (int i = 0; i < m; ++i) {
        in.push_back(AggInput{i, &x[i]});
        all.push_back(static_cast<std::size_t>(i));
      }
      for (const std::string& name : aggregator_names()) {
        for (int f : {0, 1, 3}) {
          INFO(name << ", f = " << f << ", m = " << m << ", kind " << kind);
          AggregatorConfig c;
          c.name = name;
          c.f = f;
          const auto agg = make_aggregator(c);
          if (m - 1 < agg->min_inputs()) continue;
          const std::vector<Params> fast = agg->aggregate_without(in, all);
          REQUIRE(fast.size() == all.size());
          for (std::size_t t : all) CHECK(fast[t] == agg->aggregate(without(in, t)));
        }
      }
    }
  }
}

TEST_CASE("conformance: every detector x response x round mode") {
  // An AdAMInG adversary (agent 0) among 7; thresholds so low that agents (honest ones too) get
  // flagged and cleared, so that what a flag does is exercised. Deadline rounds with jitter have
  // late updates.
  const std::vector<std::string> common = {
      "run.episodes=80",       "adversary.agents=[0]",      "defense.cusum_kappa=1",
      "defense.cusum_h=0.5",   "defense.reward_kappa=0",    "defense.reward_h=0.1",
      "network.jitter=0.015",  "coma.wait_train=24",        "defense.history_kappa=1",
      "defense.history_h=0.5", "defense.history_window=3",  "defense.dnc_kappa=0.5",
      "defense.dnc_h=0.1",     "defense.foolsgold_kappa=0", "defense.foolsgold_h=0.01",
      "defense.fld_window=3",  "defense.fld_ratio=1.2",     "defense.fld_kappa=0",
      "defense.fld_h=0.5"};
  for (const std::string& detector : detector_names()) {
    if (detector == "none") continue;
    for (const std::string& strategy : strategy_names()) {
      for (const std::string response : {"exclude", "interval"}) {
        if (strategy == "coma" && response == "interval") continue;  // refused
        for (const std::string rounds : {"sync", "deadline", "async"}) {
          INFO(detector << ", " << strategy << ", " << response << ", " << rounds);
          std::vector<std::string> sets = common;
          for (const std::string& x :
               {"defense.detector=" + detector, "federation.strategy=" + strategy,
                "defense.response=" + response, "federation.rounds=" + rounds})
            sets.push_back(x);
          if (detector == "reward_cusum" && strategy == "fedrl")
            sets.push_back("defense.eval_every=2");
          const Scenario s = test::scenario_from(kBase, sets);
          bool shut_out_checked = false;
          std::vector<int> comm_at_end;
          std::vector<bool> flagged_at_end;
          Observed obs;
          std::vector<DetectionDecision> decisions;
          const RunResult r = run_once(s, {}, [&](Federation& fed) {
            fed.set_aggregation_hook([&, f = &fed](const AggregationView& v) {
              obs.events.emplace_back(v.kind, v.round);
              std::set<int> in, out;
              for (const AggInput& x : v.inputs) in.insert(x.agent);
              for (const Reply& rep : v.replies) out.insert(rep.agent);
              obs.inputs.push_back(in);
              obs.replied.push_back(out);
              const bool alone = v.replies.size() == 1;
              for (const AggInput& x : v.inputs) {
                if (!f->flagged(x.agent) || response == "interval") continue;
                // Under exclude a flagged update is only ever in its own reply.
                CHECK((alone && v.replies[0].agent == x.agent));
                CHECK(v.kind != AggregationKind::kRound);
                shut_out_checked = true;
              }
              if (v.kind == AggregationKind::kExcluded) {
                CHECK(alone);
                CHECK(f->flagged(v.replies[0].agent));
              }
            });
            fed.set_episode_hook([&, f = &fed](std::size_t) {
              comm_at_end = f->comm_intervals();
              decisions = f->decisions();
              flagged_at_end.clear();
              for (int j = 0; j < f->num_agents(); ++j) flagged_at_end.push_back(f->flagged(j));
            });
          });
          CHECK(r.episodes.size() == 7u * 80u);
          REQUIRE(r.detection);
          CHECK(r.detector == detector);
          check_messages(r, 7, rounds == "sync");
          const auto strat = make_strategy(StrategyConfig{strategy, s.federation.coma()});
          check_participants(*strat, r, obs);
          // Decisions: in time order, about real agents, some flagged.
          bool any = false;
          Time last = 0;
          for (const auto& d : decisions) {
            CHECK(d.time >= last);
            last = d.time;
            CHECK((d.agent >= 0 && d.agent < 7));
            any = any || d.flagged;
          }
          CHECK(any);
          CHECK(r.decisions >= decisions.size());
          // The response: under interval a flagged agent's interval is above low_comm (as the
          // server holds it at the last episode's start), under exclude every interval is 1
          // (FedRL) and some flagged update was kept out.
          for (int j = 0; j < 7 && strategy == "fedrl"; ++j) {
            INFO("agent " << j);
            if (response == "interval")
              CHECK((comm_at_end[j] != 1) == flagged_at_end[j]);
            else
              CHECK(comm_at_end[j] == 1);
          }
          if (response == "exclude") CHECK(shut_out_checked);
          if (rounds == "sync") {
            const RunResult again = run_once(s);
            CHECK(again.fingerprint == r.fingerprint);
          }
        }
      }
    }
  }
}
