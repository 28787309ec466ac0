// The online detectors (SPEC 11): each detector's statistic on the example worked by hand in its
// header, and the detection metrics measured at the server's decision on a scenario whose clock is
// worked out by hand.
#include "federation/detectors/detector.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
DetectorConfig config(const std::string& name, int n, double kappa, double h) {
  DetectorConfig c;
  c.name = name;
  c.n_agents = n;
  for (const char* k : {"defense.cusum_kappa", "defense.reward_kappa"}) c.params.set(k, kappa);
  for (const char* k : {"defense.cusum_h", "defense.reward_h"}) c.params.set(k, h);
  return c;
}

// Updates of one parameter each, agents 0..n-1.
struct Updates {
  std::vector<Params> x;
  AggInputs in;
  explicit Updates(std::vector<double> v) {
    for (double d : v) x.push_back(Params::Constant(1, d));
    for (std::size_t i = 0; i < x.size(); ++i) in.push_back(AggInput{static_cast<int>(i), &x[i]});
  }
};
const std::vector<int> kAll4 = {0, 1, 2, 3};
}  // namespace

TEST_CASE("Cusum: the recursion of detector.hpp's example") {
  Cusum c(1, 1.5, 2.0);
  c.add(0, 1.5);
  CHECK(c.value(0) == 0.0);
  CHECK_FALSE(c.flagged(0));
  c.add(0, 8.5);
  CHECK(c.value(0) == 7.0);
  CHECK(c.flagged(0));
  c.add(0, 1.0);
  CHECK(c.value(0) == 6.5);
  CHECK(c.flagged(0));
  // It never goes below 0, and flags only strictly above h.
  Cusum d(1, 1.0, 2.0);
  d.add(0, -5.0);
  CHECK(d.value(0) == 0.0);
  d.add(0, 3.0);
  CHECK(d.value(0) == 2.0);
  CHECK_FALSE(d.flagged(0));
}

TEST_CASE("cusum: the header's worked example (detector_cusum.cpp)") {
  const auto det = make_detector(config("cusum", 4, 1.5, 2.0));
  REQUIRE(det);
  CHECK(det->uses_updates());
  CHECK_FALSE(det->uses_reports());
  const Updates r1({0, 1, 2, 10});  // M = 1.5, distances 1.5, 0.5, 0.5, 8.5, median 1
  CHECK(det->see_updates(r1.in, kAll4) == kAll4);
  const std::vector<double> s1 = {0, 0, 0, 7};
  for (int j = 0; j < 4; ++j) CHECK(det->statistic(j) == s1[j]);
  CHECK(det->flagged(3));
  CHECK_FALSE(det->flagged(0));
  const Updates r2({0, 1, 2, 1});  // M = 1, distances 1, 0, 1, 0, median 0.5: scores 2, 0, 2, 0
  det->see_updates(r2.in, kAll4);
  const std::vector<double> s2 = {0.5, 0, 0.5, 5.5};
  for (int j = 0; j < 4; ++j) CHECK(det->statistic(j) == s2[j]);
  CHECK(det->flagged(3));
  CHECK_FALSE(det->flagged(0));
  CHECK_FALSE(det->flagged(2));
}

TEST_CASE("cusum: only fresh updates are scored; a view without spread scores no one") {
  const auto det = make_detector(config("cusum", 4, 0.0, 100.0));
  // Agent 3 is fresh (an async answer): only it is scored, against all four.
  const Updates r1({0, 1, 2, 10});
  CHECK(det->see_updates(r1.in, {3}) == std::vector<int>{3});
  CHECK(det->statistic(3) == 8.5);
  CHECK(det->statistic(0) == 0.0);
  // Three of four updates equal: the median distance is 0, nothing is scored.
  const Updates same({1, 1, 1, 5});
  CHECK(det->see_updates(same.in, kAll4).empty());
  CHECK(det->statistic(3) == 8.5);
  // An overflowed update is as far as can be: +infinity, flagged.
  const Updates nan({0, 1, 2, std::numeric_limits<double>::quiet_NaN()});
  det->see_updates(nan.in, {3});
  CHECK(std::isinf(det->statistic(3)));
  CHECK(det->flagged(3));
}

TEST_CASE("reward_cusum: the header's worked example (detector_reward_cusum.cpp)") {
  const auto det = make_detector(config("reward_cusum", 4, 0.5, 1.0));
  REQUIRE(det);
  CHECK(det->uses_reports());
  CHECK_FALSE(det->uses_updates());
  // Reports on agents 0-3 (evaluators in a derangement): median 0.75.
  const std::vector<EvalReport> r1 = {{0, 1, 1.0}, {1, 2, 0.5}, {2, 3, -1.0}, {3, 0, 1.5}};
  CHECK(det->see_reports(r1) == kAll4);
  const std::vector<double> s1 = {0, 0, 1.25, 0};
  for (int j = 0; j < 4; ++j) CHECK(det->statistic(j) == s1[j]);
  CHECK(det->flagged(2));
  CHECK_FALSE(det->flagged(1));
  const std::vector<EvalReport> r2 = {{0, 3, 1.0}, {1, 0, 1.0}, {2, 1, 0.0}, {3, 2, 1.0}};
  det->see_reports(r2);
  CHECK(det->statistic(2) == 1.75);
  CHECK(det->flagged(2));
  // A report that was lost is not scored: agent 2 unchanged when only 0 and 1 report.
  CHECK(det->see_reports({{0, 1, 0.0}, {1, 0, 2.0}}) == std::vector<int>{0, 1});
  CHECK(det->statistic(2) == 1.75);
  CHECK(det->statistic(0) == 0.5);  // median 1, shortfall 1, minus kappa
}

TEST_CASE("detector registry: none is no component; the names are the key's values") {
  CHECK(detector_names() == std::vector<std::string>{"none", "cusum", "reward_cusum",
                                                     "history_cusum", "foolsgold", "dnc",
                                                     "fldetector"});
  CHECK(make_detector(config("none", 3, 1, 1)) == nullptr);
  CHECK(make_detector(config("nope", 3, 1, 1)) == nullptr);
}

namespace {
// FedRL, sync, 4 agents on an analytic network whose every delay is fixed: a message (324
// parameters x 4 bytes + 64 = 1360 bytes) takes 0.05 s latency + 1360 / 1.36e7 = 0.0001 s, an
// episode takes its update time 0.01 s (no step time), an aggregation 0.0005 s. Round k: episodes
// begin at b_k, updates leave at b_k + 0.01 and all arrive at b_k + 0.0601, the round closes (the
// detector decides) at T_k = b_k + 0.0606, replies arrive at b_k + 0.1107 = b_{k+1}. So
// T_k = (k - 1) 0.1107 + 0.0606 s, and agent 0 (AdAMInG, lambda 3, from episode 3) sends its first
// attacking update at b_3 + 0.01 = 0.2314 s.
const char* kClock =
    "[run]\nepisodes = 8\neval_episodes = 0\nevents = true\n"
    "[federation]\nn_agents = 4\nalpha_t = 10\naggregation_time = 0.0005\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\"]\n"
    "[learner]\nlr = 1.25\n"
    "[timing]\nstep_time = 0.0\nupdate_time = 0.01\n"
    "[network]\nmodel = \"analytic\"\nlatency = [\"0.05\"]\nbandwidth = [\"1.36e7\"]\n"
    "[adversary]\nagents = [0]\nattack = \"adaming\"\nlambda = 3.0\nstart_episode = 3\n"
    "[defense]\ndetector = \"cusum\"\ncusum_kappa = 1.2\ncusum_h = 0.5\n";
constexpr Time kRound = 110'700'000, kClose = 60'600'000;  // ns
}  // namespace

TEST_CASE("detection: latency is measured at the server's decision (a clock worked by hand)") {
  const RunResult r = run_scenario(test::scenario_from(kClock));
  // The hand-worked clock holds for every round.
  REQUIRE(r.rounds.size() == 8);
  for (const auto& rr : r.rounds) CHECK(rr.closed == (rr.round - 1) * kRound + kClose);
  REQUIRE(r.detection);
  CHECK(r.detector == "cusum");
  REQUIRE(r.detection_adversaries.size() == 1);
  const AdversaryDetection& d = r.detection_adversaries[0];
  CHECK(d.attack_start_episode == 3);
  REQUIRE(d.attack_start_seconds.has_value());
  CHECK(*d.attack_start_seconds == to_seconds(2 * kRound + 10'000'000));  // 0.2314 s
  CHECK(*d.attack_start_round == 3);
  // Its first attacking update (-3 mu, far from the three honest ones) is flagged in round 3.
  REQUIRE(d.detected_round.has_value());
  CHECK(*d.detected_round == 3);
  const Time decided = 2 * kRound + kClose;  // T_3 = 0.2820 s
  CHECK(*d.detected_seconds == to_seconds(decided));
  CHECK(*d.latency_seconds == to_seconds(decided) - to_seconds(2 * kRound + 10'000'000));
  CHECK(*d.latency_seconds == doctest::Approx(0.0506).epsilon(1e-12));
  // The end of its last unflagged episode (the old measure) was 0.2314 s: latency 0.
  CHECK(*d.latency_seconds > 0.05);
  // Every honest agent ended its episode 3 at 0.2314 s, when the attack started (inclusive), and
  // no other before the decision: 1 honest episode; the adversary's own count is 1 as well.
  CHECK(*d.latency_episodes == 1.0);
  CHECK(*d.latency_adversary_episodes == 1);
  CHECK(*d.latency_rounds == 1);  // round 3 itself
  CHECK_FALSE(d.flagged_before_attack);
  // The trace's flag event carries the same time.
  std::istringstream csv(events_csv(r));
  std::string line;
  bool traced = false;
  while (std::getline(csv, line))
    if (line.find(",flag,0,3,1") != std::string::npos)
      traced = line.rfind(std::to_string(decided) + ",", 0) == 0;
  CHECK(traced);
  // False alarms per honest agent-episode: 3 honest agents x 8 episodes.
  CHECK(r.honest_agent_episodes == 24);
  CHECK(r.pretrain_episodes == 0);
  CHECK_FALSE(r.false_alarm_rate_pretrain.has_value());
}

TEST_CASE(
    "detection: exclude keeps a flagged update out of every aggregate; it still gets replies") {
  Scenario s = test::scenario_from(kClock, {"run.episodes=20"});
  std::vector<int> in_rounds(4, 0), replied(4, 0), excluded_replies(4, 0);
  bool checked = false;
  run_once(s, {}, [&](Federation& fed) {
    fed.set_aggregation_hook([&, f = &fed](const AggregationView& v) {
      for (const Reply& rep : v.replies) ++replied[rep.agent];
      if (v.kind == AggregationKind::kExcluded) {
        REQUIRE(v.replies.size() == 1);
        CHECK(f->flagged(v.replies[0].agent));
        ++excluded_replies[v.replies[0].agent];
        return;
      }
      for (const AggInput& x : v.inputs) {
        CHECK_FALSE(f->flagged(x.agent));
        ++in_rounds[x.agent];
      }
      checked = true;
    });
  });
  CHECK(checked);
  // Agent 0 is flagged from round 3 on: its updates entered rounds 1 and 2 only, and it was
  // replied to in every round.
  CHECK(in_rounds[0] == 2);
  CHECK(excluded_replies[0] == 18);
  CHECK(replied[0] == 20);
  for (int j = 1; j < 4; ++j) CHECK(replied[j] == 20);
}

TEST_CASE("detection: the interval response inside the federation, on the hand-worked clock") {
  // kClock with defense.response = "interval", coma.high_comm = 2, 12 episodes. FedRL sends at
  // episodes k with k % interval == 0; every round close that holds a flagged agent's update sets
  // its interval to high_comm the first time, then doubles it. Agent 0 is flagged at T_3: 2, so
  // it sends at episode 4 (still flagged at T_4: 4), then at episode 8 (8), then no more. Its
  // episodes: 1-4 end at (k - 1) kRound + 10 ms as before; 5 begins with round 4's reply at
  // 4 kRound; 6, 7 and 8 follow at once (10 ms each: it waits for no reply); its update of episode
  // 8 arrives long before the honest agents' (round 8 closes at 7 kRound + kClose), whose reply
  // starts its episode 9 at 8 kRound; 10 to 12 follow at once.
  const RunResult r = run_scenario(test::scenario_from(
      kClock, {"run.episodes=12", "defense.response=\"interval\"", "coma.high_comm=2"}));
  std::vector<int> interval;
  std::vector<Time> ended;
  for (const EpisodeRecord& e : r.episodes)
    if (e.agent == 0) {
      interval.push_back(e.interval);
      ended.push_back(e.sim_time);
    }
  CHECK(interval == std::vector<int>{1, 1, 1, 2, 4, 4, 4, 4, 8, 8, 8, 8});
  const Time ms = 1'000'000;
  CHECK(ended == std::vector<Time>{10 * ms, kRound + 10 * ms, 2 * kRound + 10 * ms,
                                   3 * kRound + 10 * ms, 4 * kRound + 10 * ms, 4 * kRound + 20 * ms,
                                   4 * kRound + 30 * ms, 4 * kRound + 40 * ms, 8 * kRound + 10 * ms,
                                   8 * kRound + 20 * ms, 8 * kRound + 30 * ms,
                                   8 * kRound + 40 * ms});
  // Its sends: episodes 1, 2, 3, 4 and 8 only.
  std::istringstream csv(events_csv(r));
  std::string line;
  std::vector<Time> sent;
  while (std::getline(csv, line))
    if (line.find(",send,0,-1,") != std::string::npos) sent.push_back(std::stoll(line));
  CHECK(sent == std::vector<Time>{ended[0], ended[1], ended[2], ended[3], ended[7]});
}

namespace {
// Async rounds, 4 agents, analytic network with fixed delays: agent 0 (AdAMInG, lambda 3, from
// its first episode) on a slow link (0.1 s latency each way), the honest agents on a fast one (no
// latency). A message is 1360 bytes: 1360 / 1.36e7 = 0.0001 s of transfer on every link. Episodes
// take their update time only (no step time): agent 0 0.0025 s, the others 0.01 s. An async
// update is answered when it arrives. Honest agent i: episode k ends at 0.01 + (k - 1) 0.0102 s
// (0.01 s of episode, 0.0001 s up, 0.0001 s down). Agent 0's first update (the attack) leaves at
// 0.0025 s and arrives at 0.1026 s, where it is flagged (kappa 1.2, h 0.5: one update scoring
// over 1.7). Honest episodes ended in [0.0025, 0.1026] s: k = 1 (0.01 s) to 10 (0.1018 s), 10
// each; the adversary's own: 1.
const char* kAsyncClock =
    "[run]\nepisodes = 6\neval_episodes = 0\n"
    "[federation]\nn_agents = 4\nrounds = \"async\"\nalpha_t = 10\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\"]\n"
    "[learner]\nlr = 1.25\n"
    "[timing]\nstep_time = 0.0\nupdate_time = [0.0025, 0.01, 0.01, 0.01]\n"
    "[network]\nmodel = \"analytic\"\nlatency = [\"0.1\", \"0\", \"0\", \"0\"]\n"
    "bandwidth = [\"1.36e7\"]\n"
    "[adversary]\nagents = [0]\nattack = \"adaming\"\nlambda = 3.0\n"
    "[defense]\ndetector = \"cusum\"\ncusum_kappa = 1.2\ncusum_h = 0.5\n";
}  // namespace

TEST_CASE("detection under async rounds: latency in honest episodes (a clock worked by hand)") {
  const RunResult r = run_scenario(test::scenario_from(kAsyncClock, {"run.episodes=40"}));
  // The clock: honest episode ends and the adversary's first.
  for (const auto& e : r.episodes) {
    if (e.agent != 0 && e.episode <= 12)
      CHECK(e.sim_time == 10'000'000 + (e.episode - 1) * 10'200'000);
    if (e.agent == 0 && e.episode == 1) CHECK(e.sim_time == 2'500'000);
  }
  REQUIRE(r.detection_adversaries.size() == 1);
  const AdversaryDetection& d = r.detection_adversaries[0];
  REQUIRE(d.attack_start_seconds.has_value());
  CHECK(*d.attack_start_seconds == to_seconds(2'500'000));
  REQUIRE(d.detected_seconds.has_value());
  CHECK(*d.detected_seconds == to_seconds(102'600'000));
  CHECK_FALSE(d.flagged_before_attack);
  CHECK(*d.latency_episodes == 10.0);
  CHECK(*d.latency_adversary_episodes == 1);
}

namespace {
// Deadline rounds (0.02 s), 4 agents on the ideal network (a message arrives when it is sent):
// agent 0 (AdAMInG, lambda 3) sends 0.002 s into each episode (update time only, no steps),
// agents 1 and 2 after 0.015 s, agent 3 after 0.03 s. A round opened by agent 0's update closes
// at 0.022 s with agents 0-2 and answers 3 late; once agent 0 is flagged (exclude) its update no
// longer opens a round: agent 1's does, at 0.015 s, and the deadline then runs out at 0.035 s,
// after agent 3 arrived.
const char* kDeadline =
    "[run]\nepisodes = 30\neval_episodes = 0\n"
    "[federation]\nn_agents = 4\nrounds = \"deadline\"\ndeadline = 0.02\nalpha_t = 10\n"
    "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\"]\n"
    "[learner]\nlr = 1.25\n"
    "[timing]\nstep_time = 0.0\nupdate_time = [0.002, 0.015, 0.015, 0.03]\n"
    "[adversary]\nagents = [0]\nattack = \"adaming\"\nlambda = 3.0\n"
    "[defense]\ndetector = \"cusum\"\ncusum_kappa = 1.2\ncusum_h = 0.5\n";
}  // namespace

TEST_CASE("deadline rounds: an excluded agent's update does not open a round") {
  const RunResult r = run_scenario(test::scenario_from(kDeadline));
  REQUIRE(r.detection_adversaries.size() == 1);
  const AdversaryDetection& d = r.detection_adversaries[0];
  REQUIRE(d.detected_round.has_value());
  // When each agent's update of round k arrived (its episode k's end: ideal network).
  std::map<std::pair<int, long>, Time> sent;
  for (const auto& e : r.episodes) sent[{e.agent, e.episode}] = e.sim_time;
  int before = 0, after = 0;
  for (const auto& rr : r.rounds) {
    const Time adv = sent.at({0, rr.round}), first_honest = sent.at({1, rr.round});
    if (rr.round <= *d.detected_round) {
      CHECK(rr.opened == adv);  // its update came first and opened the round
      ++before;
    } else {
      // Flagged from then on: the round's clock starts at agent 1's update, 0.013 s later.
      CHECK(rr.opened == first_honest);
      CHECK(rr.opened == adv + 13'000'000);
      ++after;
    }
  }
  CHECK(before >= 1);
  CHECK(after >= 20);
  // Agent 3 was late in the rounds agent 0 opened; in the others it arrives 0.015 s after agent
  // 1, within the deadline, once it has caught up with the rounds' pace.
  CHECK(r.late_updates < static_cast<std::uint64_t>(before + 10));
}
