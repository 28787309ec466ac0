#include <doctest/doctest.h>

#include <map>

#include "engine/simulation.hpp"
#include "experiments/runner.hpp"
#include "federation/protocol.hpp"
#include "network/network_model.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
// 4 agents, agent 0 ten times slower, analytic network.
const char* kStraggler =
    "[run]\nepisodes = 60\neval_episodes = 10\n"
    "[federation]\nn_agents = 4\nalpha_t = 10\ndeadline = 0.03\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\"]\n"
    "[learner]\nlr = 1.25\n"
    "[timing]\nstep_time = [0.01, 0.001, 0.001, 0.001]\nupdate_time = [0.02, 0.002, 0.002, 0.002]\n"
    "[network]\nmodel = \"analytic\"\nlatency = [\"0.002\"]\n";

double cycle(const RunResult& r, int agent) { return r.agents.at(agent).mean_cycle_seconds; }
}  // namespace

TEST_CASE("sync: the network changes the clock, never the learning") {
  const RunResult ideal = run_scenario(test::scenario_from(kStraggler, {"network.model=ideal"}));
  const RunResult analytic = run_scenario(test::scenario_from(kStraggler));
  const RunResult slow = run_scenario(
      test::scenario_from(kStraggler, {"network.latency=[\"0.05\"]", "network.jitter=0.01"}));
  CHECK(ideal.params_fingerprint == analytic.params_fingerprint);
  CHECK(ideal.params_fingerprint == slow.params_fingerprint);
  CHECK(ideal.sim_time_seconds < analytic.sim_time_seconds);
  CHECK(analytic.sim_time_seconds < slow.sim_time_seconds);
  // Under sync every agent cycles at the straggler's pace.
  CHECK(cycle(analytic, 1) == doctest::Approx(cycle(analytic, 0)).epsilon(0.15));
  CHECK(cycle(analytic, 1) >
        3 * cycle(run_scenario(test::scenario_from(
                      kStraggler, {"timing.step_time=0.001", "timing.update_time=0.002"})),
                  1));
}

TEST_CASE("async: fast agents are not held back; every update is answered at once") {
  const RunResult sync = run_scenario(test::scenario_from(kStraggler));
  const RunResult as = run_scenario(test::scenario_from(kStraggler, {"federation.rounds=async"}));
  CHECK(cycle(as, 1) < 0.5 * cycle(sync, 1));
  CHECK(cycle(as, 0) > 3 * cycle(as, 1));
  CHECK(as.rounds.size() == 4 * 60);  // one answer per update
  for (const auto& r : as.rounds) CHECK(r.m >= 1);
  const RunResult again =
      run_scenario(test::scenario_from(kStraggler, {"federation.rounds=async"}));
  CHECK(as.fingerprint == again.fingerprint);
}

TEST_CASE("deadline: rounds close without the straggler; its late updates are answered alone") {
  const RunResult d = run_scenario(test::scenario_from(kStraggler, {"federation.rounds=deadline"}));
  CHECK(d.late_updates > 0);
  int partial = 0;
  for (const auto& r : d.rounds) {
    CHECK(r.m >= 1);
    CHECK(r.m <= 4);
    partial += r.m < 4 ? 1 : 0;
  }
  CHECK(partial > 0);
  // Everyone finished all episodes (the run would have thrown otherwise).
  CHECK(d.episodes.size() == 4 * 60);
  const RunResult sync = run_scenario(test::scenario_from(kStraggler));
  CHECK(cycle(d, 1) < cycle(sync, 1));
  const RunResult again =
      run_scenario(test::scenario_from(kStraggler, {"federation.rounds=deadline"}));
  CHECK(d.fingerprint == again.fingerprint);
}

TEST_CASE("an outage never deadlocks a run, and nothing missing is averaged in") {
  // Reliable transport under sync: rounds stall until the outage ends, then go on.
  const RunResult base = run_scenario(test::scenario_from(kStraggler));
  const RunResult out =
      run_scenario(test::scenario_from(kStraggler, {"network.outages=[\"agent:2@1.0-3.0\"]"}));
  CHECK(out.retransmissions > 0);
  CHECK(out.sim_time_seconds > base.sim_time_seconds + 1.0);
  CHECK(out.params_fingerprint == base.params_fingerprint);  // sync: learning unchanged
  // Lossy transport under deadline rounds with a reply timeout: lost messages are given up,
  // rounds aggregate only what arrived (m < n), every agent still finishes.
  const RunResult lossy = run_scenario(
      test::scenario_from(kStraggler, {"federation.rounds=deadline", "network.transport=lossy",
                                       "network.loss=0.2", "federation.reply_timeout=0.5"}));
  CHECK(lossy.lost > 0);
  CHECK(lossy.episodes.size() == 4 * 60);
  int partial = 0;
  for (const auto& r : lossy.rounds) partial += r.m < 4 ? 1 : 0;
  CHECK(partial > 0);
  // A lossy transport without a reply timeout is refused before anything runs, blamed on the key
  // the user set.
  CHECK(test::load_error(kStraggler, {"federation.rounds=deadline", "network.transport=lossy"})
            .find("--set: network.transport: expected \"reliable\" unless "
                  "federation.reply_timeout > 0") != std::string::npos);
}

TEST_CASE("federation.alpha_min: every round's alpha stops at the floor") {
  const Scenario s = test::scenario_from(kStraggler, {"federation.alpha_min=0.9"});
  auto run = prepare_run(s);
  run->sim->run();
  REQUIRE(run->fed->finished());
  const auto& rounds = run->fed->rounds();
  REQUIRE(rounds.size() > 20);
  for (const auto& r : rounds) CHECK(r.alpha >= 0.9 - 1e-15);
  // alpha_t = 10: the decay is over after round 10, alpha sits at the floor.
  CHECK(rounds.back().alpha == doctest::Approx(0.9));
  // The floor changes the learning: a different final state from the paper's schedule.
  auto plain = prepare_run(test::scenario_from(kStraggler));
  plain->sim->run();
  CHECK(plain->fed->rounds().back().alpha == doctest::Approx(0.25));
}

TEST_CASE("a robust rule in rounds too small for it answers with own parameters, counted") {
  // trimmed_mean with f = 1 needs c >= 3: full rounds of 4 give c = 3 under scope others; deadline
  // rounds without the straggler give m = 3, c = 2: those replies fall back.
  const RunResult d = run_scenario(test::scenario_from(
      kStraggler, {"federation.rounds=deadline", "defense.aggregator=trimmed_mean"}));
  CHECK(d.late_updates > 0);
  CHECK(d.fallback_replies > 0);
  CHECK(d.fallback_replies < d.aggregated_replies);
  // Under sync every round is full: no fallback; the mean never falls back.
  CHECK(run_scenario(test::scenario_from(kStraggler, {"defense.aggregator=trimmed_mean"}))
            .fallback_replies == 0);
  const RunResult mean =
      run_scenario(test::scenario_from(kStraggler, {"federation.rounds=deadline"}));
  CHECK(mean.fallback_replies == 0);
  // Either way every update gets one reply from the aggregator: 4 agents x 60 episodes.
  CHECK(mean.aggregated_replies == 240);
  CHECK(d.aggregated_replies == 240);
}

namespace {
// Delivers every message after 1 ms, except the updates `slow` names: (agent, round) -> delay.
class ScriptedNetwork final : public NetworkModel {
 public:
  ScriptedNetwork(int n, std::map<std::pair<int, std::int64_t>, Time> slow)
      : NetworkModel(n), slow_(std::move(slow)) {}
  std::string name() const override { return "scripted"; }
  void send(Simulation& sim, Message msg, Deliver on_delivery, Lost) override {
    count_sent(msg);
    Time delay = from_seconds(0.001);
    if (msg.kind == kUpdate && msg.dst == kServerNode) {
      const auto it = slow_.find({msg.src, msg.round});
      if (it != slow_.end()) delay = it->second;
    }
    sim.schedule_in(delay, [this, &sim, msg, cb = std::move(on_delivery)] {
      count_delivered(msg);
      if (msg.kind == kUpdate) arrived[{msg.src, msg.round}] = sim.now();
      cb(msg);
    });
  }
  Time worst_delivery(int, bool, std::uint64_t) const override { return from_seconds(2.0); }
  std::map<std::pair<int, std::int64_t>, Time> arrived;  // update (agent, round) -> delivery

 private:
  std::map<std::pair<int, std::int64_t>, Time> slow_;
};
}  // namespace

TEST_CASE("a round does not wait for an agent already past it") {
  // Two agents, sync rounds, a reply timeout of 50 ms. Both updates of round 2 are held up in the
  // network (agent 0's 1 s, agent 1's 2 s): both agents time out and go on, rounds 3 to 5 close
  // among them. Agent 0's round-2 update then opens round 2 at t0 + 1 s; agent 1 is past round 2
  // (its round-5 update came), so round 2 closes at once with agent 0 alone (after the server's
  // aggregation time, federation.aggregation_time), and agent 1's
  // round-2 update, a second later, is answered as late. (Waiting for it would close round 2 at
  // t0 + 2 s with both: the filter at round creation is what decides, not skipped(), since agent
  // 1's next update says it sent round 2.)
  const Scenario s = test::scenario_from(
      "[run]\nepisodes = 5\neval_episodes = 0\n"
      "[federation]\nn_agents = 2\nreply_timeout = 0.05\n"
      "[env]\nmazes = [\"maze00\", \"maze01\"]\n");
  auto owned = std::make_unique<ScriptedNetwork>(
      2, std::map<std::pair<int, std::int64_t>, Time>{{{0, 2}, from_seconds(1.0)},
                                                      {{1, 2}, from_seconds(2.0)}});
  ScriptedNetwork* net = owned.get();
  auto run = prepare_run(s, std::move(owned));
  std::map<long, std::pair<Time, std::vector<int>>> rounds;  // kRound aggregations
  run->fed->set_aggregation_hook([&](const AggregationView& v) {
    if (v.kind != AggregationKind::kRound) return;
    std::vector<int> who;
    for (const AggInput& x : v.inputs) who.push_back(x.agent);
    rounds[v.round] = {run->sim->now(), who};
  });
  run->sim->run();
  REQUIRE(run->fed->finished());
  REQUIRE(net->arrived.count({0, 2}) == 1);
  REQUIRE(net->arrived.count({1, 2}) == 1);
  REQUIRE(net->arrived.count({1, 5}) == 1);
  CHECK(net->arrived.at({1, 5}) < net->arrived.at({0, 2}));  // agent 1 past round 2 by then
  REQUIRE(rounds.count(2) == 1);
  CHECK(rounds.at(2).second == std::vector<int>{0});
  // It closes when agent 0's update is in: the server's aggregation time after it.
  CHECK(rounds.at(2).first == net->arrived.at({0, 2}) + s.federation.aggregation_time);
  for (long k = 3; k <= 5; ++k) CHECK(rounds.at(k).second == std::vector<int>{0, 1});
  CHECK(run->fed->counters().late_updates == 1);  // agent 1's round-2 update
}
