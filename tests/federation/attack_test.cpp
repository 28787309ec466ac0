#include "federation/attacks/attack.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "agents/episode.hpp"
#include "agents/learner.hpp"
#include "agents/policies.hpp"
#include "engine/rng.hpp"
#include "engine/simulation.hpp"
#include "experiments/runner.hpp"
#include "federation/federation.hpp"
#include "test_util.hpp"

using namespace fedrl;

TEST_CASE("AdAMInG with lambda = n-1 cancels the others exactly after the second round") {
  for (int n : {4, 8}) {
    const Scenario s = test::scenario_from(
        "",
        {"federation.n_agents=" + std::to_string(n), "run.episodes=2", "learner.lr=0",
         "federation.init_value=0.5", "federation.alpha_schedule=constant", "adversary.agents=[0]",
         "adversary.attack=adaming", "adversary.lambda=" + std::to_string(n - 1)});
    auto run = prepare_run(s);
    run->sim->run();
    REQUIRE(run->fed->finished());
    for (int i = 1; i < n; ++i) {
      const Params& p = run->fed->params(i);
      CHECK(p.cwiseAbs().maxCoeff() == 0.0);
    }
  }
}

TEST_CASE("AdAMInG cancellation holds approximately for any n >= 3") {
  // The mean rule computes alpha x + beta (S - x) (the bits the fingerprints pin): outside n = 4
  // and 8 the cancellation leaves rounding residue, stated as 1e-14 for parameters of order 1
  // (docs/model.md, Metrics).
  for (int n : {3, 5, 7, 12}) {
    const Scenario s = test::scenario_from(
        "", {"federation.n_agents=" + std::to_string(n), "run.episodes=2", "learner.lr=0",
             "federation.init_value=0.3", "federation.alpha_schedule=constant",
             "adversary.agents=[0]", "adversary.lambda=" + std::to_string(n - 1)});
    auto run = prepare_run(s);
    run->sim->run();
    for (int i = 1; i < n; ++i) CHECK(run->fed->params(i).cwiseAbs().maxCoeff() < 1e-14);
  }
}

namespace {
struct Exchange {
  Params initial, own, sent, received;
  SmoothingWeights w;
};
// The reply the server would send to agent 0 among `xs` (agent 0 first).
Exchange exchange_for(const std::vector<Params>& xs, double alpha) {
  Exchange e;
  const int m = static_cast<int>(xs.size());
  e.w = {alpha, (1 - alpha) / (m - 1), m};
  e.sent = xs[0];
  std::vector<std::pair<int, const Params*>> in;
  for (int i = 0; i < m; ++i) in.emplace_back(i, &xs[i]);
  e.received = smoothing_average(in, e.w)[0].second;
  e.initial = Params::Zero(xs[0].size());
  e.own = xs[0];
  return e;
}
}  // namespace

TEST_CASE("the recovered mean equals the true mean of the others") {
  Rng rng(4);
  std::vector<Params> xs(6, Params(9));
  for (auto& x : xs)
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.normal();
  Params truth = Params::Zero(9);
  for (int j = 1; j < 6; ++j) truth += xs[j];
  truth /= 5.0;
  for (double alpha : {0.9, 0.5, 1.0 / 6}) {
    Exchange e = exchange_for(xs, alpha);
    Rng r(1);
    AttackInput in{e.initial, e.own, true, e.sent, e.received, e.w, r};
    Params mu;
    REQUIRE(recover_mean(in, mu));
    CHECK((mu - truth).cwiseAbs().maxCoeff() < 1e-12);
  }
  // Nothing to recover before an exchange or with beta = 0.
  Exchange e = exchange_for(xs, 1.0);
  Rng r(1);
  Params mu;
  CHECK_FALSE(recover_mean(AttackInput{e.initial, e.own, true, e.sent, e.received, e.w, r}, mu));
  CHECK_FALSE(recover_mean(AttackInput{e.initial, e.own, false, e.sent, e.received, e.w, r}, mu));
}

TEST_CASE("norm matching: Random and OppositeGoal share lambda * ||mu|| in their direction") {
  Rng rng(8);
  std::vector<Params> xs(4, Params(12));
  for (auto& x : xs)
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.normal(1.0, 2.0);
  Exchange e = exchange_for(xs, 0.4);
  Params mu;
  Rng r0(1);
  REQUIRE(recover_mean(AttackInput{e.initial, e.own, true, e.sent, e.received, e.w, r0}, mu));
  for (double lambda : {1.0, 3.0}) {
    for (const char* name : {"random", "random_fixed", "opposite_goal", "adaming"}) {
      AttackConfig c;
      c.name = name;
      c.lambda = lambda;
      auto a = make_attack(c);
      REQUIRE(a);
      Rng r(2);
      const Params out = a->share(AttackInput{e.initial, e.own, true, e.sent, e.received, e.w, r});
      CHECK(out.norm() == doctest::Approx(lambda * mu.norm()).epsilon(1e-12));
      if (std::string(name) == "opposite_goal")
        CHECK((out / out.norm() - e.own / e.own.norm()).norm() < 1e-12);
      if (std::string(name) == "adaming") CHECK((out + lambda * mu).norm() < 1e-12);
    }
  }
  // Before any exchange every attack that works from mu sends the initial parameters.
  for (const char* name : {"random", "random_fixed", "opposite_goal", "adaming", "ipm"}) {
    AttackConfig c;
    c.name = name;
    Rng r(2);
    const Params out =
        make_attack(c)->share(AttackInput{e.initial, e.own, false, e.sent, e.received, e.w, r});
    CHECK(out == e.initial);
  }
  // Without norm matching, Random's scale is sigma.
  AttackConfig c;
  c.name = "random";
  c.norm_match = false;
  c.params.set("adversary.sigma", 0.5);
  Params big(20000);
  big.setZero();
  Rng r(3);
  const Params out = make_attack(c)->share(
      AttackInput{big, big, true, big, big, SmoothingWeights{0.5, 0.5, 2}, r});
  CHECK(std::sqrt(out.squaredNorm() / out.size()) == doctest::Approx(0.5).epsilon(0.02));
  CHECK(make_attack(AttackConfig{"nope"}) == nullptr);
}

TEST_CASE("Random draws come from the adversary's own stream: fresh every round") {
  AttackConfig c;
  c.name = "random";
  c.norm_match = false;
  auto a = make_attack(c);
  Params z = Params::Zero(5);
  Rng r(9);
  AttackInput in{z, z, true, z, z, SmoothingWeights{0.5, 0.5, 2}, r};
  const Params first = a->share(in);
  const Params second = a->share(in);
  CHECK(first != second);
  Rng r2(9);
  AttackInput in2{z, z, true, z, z, SmoothingWeights{0.5, 0.5, 2}, r2};
  CHECK(a->share(in2) == first);
}

TEST_CASE("random_fixed keeps one draw for the whole run; only its norm follows ||mu||") {
  Rng rng(8);
  std::vector<Params> xs(4, Params(12));
  for (auto& x : xs)
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.normal(1.0, 2.0);
  const Exchange e1 = exchange_for(xs, 0.4);
  for (auto& x : xs) x *= 3.0;
  const Exchange e2 = exchange_for(xs, 0.7);
  Params mu1, mu2;
  Rng r0(1);
  REQUIRE(recover_mean(AttackInput{e1.initial, e1.own, true, e1.sent, e1.received, e1.w, r0}, mu1));
  REQUIRE(recover_mean(AttackInput{e2.initial, e2.own, true, e2.sent, e2.received, e2.w, r0}, mu2));
  AttackConfig c;
  c.name = "random_fixed";
  auto a = make_attack(c);
  REQUIRE(a);
  Rng r(5);
  // Before the first exchange: the initial parameters (the draw is made and kept).
  CHECK(a->share(AttackInput{e1.initial, e1.own, false, e1.sent, e1.received, e1.w, r}) ==
        e1.initial);
  const Params p1 = a->share(AttackInput{e1.initial, e1.own, true, e1.sent, e1.received, e1.w, r});
  const Params p2 = a->share(AttackInput{e2.initial, e2.own, true, e2.sent, e2.received, e2.w, r});
  CHECK(p1.norm() == doctest::Approx(mu1.norm()).epsilon(1e-12));
  CHECK(p2.norm() == doctest::Approx(mu2.norm()).epsilon(1e-12));
  CHECK((p1 / p1.norm() - p2 / p2.norm()).norm() < 1e-12);
  // The kept draw is the first one from the adversary's stream, as `random` would draw it.
  AttackConfig cf;
  cf.name = "random";
  Rng rf(5);
  const Params fresh =
      make_attack(cf)->share(AttackInput{e1.initial, e1.own, true, e1.sent, e1.received, e1.w, rf});
  CHECK((fresh - p1).norm() < 1e-12);
  // `random` itself draws afresh: the next direction differs.
  CHECK((make_attack(cf)->share(
             AttackInput{e1.initial, e1.own, true, e1.sent, e1.received, e1.w, rf}) /
             mu1.norm() -
         fresh / mu1.norm())
            .norm() > 1e-3);
}

namespace {
Params vec(std::initializer_list<double> v) {
  Params p(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) p[i++] = x;
  return p;
}
// Shares of attack `name` with omniscient knowledge of the honest updates `honest`.
Params omniscient_share(const std::string& name, const std::vector<Params>& honest,
                        double lambda = 1.0, double z = -1.0) {
  AttackConfig c;
  c.name = name;
  c.knowledge = "omniscient";
  c.lambda = lambda;
  c.params.set("adversary.alie_z", z);
  c.n_agents = 12;
  c.n_adversaries = 3;
  std::vector<const Params*> ptrs;
  for (const auto& h : honest) ptrs.push_back(&h);
  const HonestView view = honest_view(ptrs);
  const Params zero = Params::Zero(honest.front().size());
  Rng r(1);
  return make_attack(c)->share(
      AttackInput{zero, zero, true, zero, zero, SmoothingWeights{0.5, 0.5, 2}, r, &view});
}
}  // namespace

TEST_CASE("ALIE: z_max = Phi^-1((n - s)/n), s = floor(n/2 + 1) - f, and mu_t - z sigma_t") {
  // n = 12, f = 3: s = 7 - 3 = 4, Phi^-1(8/12): Phi(0.4307) = 0.66667 (normal table).
  CHECK(alie_z_max(12, 3) == doctest::Approx(0.4307273).epsilon(1e-6));
  // n = 12, f = 1: s = 6, Phi^-1(0.5) = 0: ALIE sends the honest mean.
  CHECK(std::abs(alie_z_max(12, 1)) < 1e-15);
  // n = 50, f = 12 (Baruch et al.'s setting): s = 26 - 12 = 14, Phi^-1(36/50) = Phi^-1(0.72):
  // Phi(0.5828) = 0.72.
  CHECK(alie_z_max(50, 12) == doctest::Approx(0.5828).epsilon(1e-4));
  // More adversaries than floor(n/2 + 1): s <= 0, no finite z.
  CHECK(std::isinf(alie_z_max(4, 3)));
  // Honest (1, 0), (3, 4): mu_t = (2, 2), sample std (sqrt 2, sqrt 8); z = 1:
  // (2 - sqrt 2, 2 - sqrt 8) = (0.5858, -0.8284).
  const Params x = omniscient_share("alie", {vec({1, 0}), vec({3, 4})}, 1.0, 1.0);
  CHECK(x[0] == doctest::Approx(2 - std::sqrt(2.0)).epsilon(1e-14));
  CHECK(x[1] == doctest::Approx(2 - std::sqrt(8.0)).epsilon(1e-14));
  // Default z: z_max(12, 3) = 0.4307.
  const Params d = omniscient_share("alie", {vec({1, 0}), vec({3, 4})});
  CHECK(d[0] == doctest::Approx(2 - 0.4307273 * std::sqrt(2.0)).epsilon(1e-6));
}

TEST_CASE("Min-Max and Min-Sum: the gamma bound holds and is tight within the bisection") {
  // Honest (0, 0), (2, 0), (0, 2): mu_t = (2/3, 2/3), p = -(1, 1)/sqrt 2.
  const std::vector<Params> h = {vec({0, 0}), vec({2, 0}), vec({0, 2})};
  const Params mu = vec({2.0 / 3, 2.0 / 3});
  const Params p = -vec({1, 1}) / std::sqrt(2.0);
  const double resolution = kGammaStart / std::pow(2.0, kGammaSteps - 1);
  auto farthest = [&](const Params& x) {
    double far = 0;
    for (const auto& y : h) far = std::max(far, (x - y).norm());
    return far;
  };
  auto sum_sq = [&](const Params& x) {
    double s = 0;
    for (const auto& y : h) s += (x - y).squaredNorm();
    return s;
  };
  // Min-Max: the honest spread is sqrt 8; with a = gamma / sqrt 2, (4/3 + a)^2 + (2/3 - a)^2 = 8:
  // 9a^2 + 6a - 26 = 0, a = (sqrt 972 - 6)/18, gamma = 1.97809.
  const Params mm = omniscient_share("min_max", h);
  const double gmm = (mm - mu).dot(p);
  CHECK(gmm == doctest::Approx(std::sqrt(2.0) * (std::sqrt(972.0) - 6) / 18).epsilon(1e-7));
  CHECK((mm - (mu + gmm * p)).norm() < 1e-12);
  CHECK(farthest(mm) <= std::sqrt(8.0));
  CHECK(farthest(mu + (gmm + resolution) * p) > std::sqrt(8.0));
  // Min-Sum: the bound is max(8, 12, 12) = 12; 3 gamma^2 + 16/3 = 12: gamma = sqrt(20/9).
  const Params ms = omniscient_share("min_sum", h);
  const double gms = (ms - mu).dot(p);
  CHECK(gms == doctest::Approx(std::sqrt(20.0 / 9)).epsilon(1e-7));
  CHECK(sum_sq(ms) <= 12.0);
  CHECK(sum_sq(mu + (gms + resolution) * p) > 12.0);
  // Identical honest updates: sigma_t = 0, no direction: both send mu_t.
  CHECK(omniscient_share("min_max", {vec({1, 2}), vec({1, 2})}) == vec({1, 2}));
  CHECK(omniscient_share("min_sum", {vec({1, 2}), vec({1, 2})}) == vec({1, 2}));
  // IPM (lambda 0.5): honest (2, 0), (0, 4): -0.5 (1, 2) = (-0.5, -1).
  CHECK(omniscient_share("ipm", {vec({2, 0}), vec({0, 4})}, 0.5) == vec({-0.5, -1}));
}

TEST_CASE("sign_flip reflects its own update through its last reply") {
  AttackConfig c;
  c.name = "sign_flip";
  c.lambda = 2.0;
  const Params prev = vec({1, 1}), local = vec({3, 0}), init = vec({0, 0});
  Rng r(1);
  // (1, 1) - 2 ((3, 0) - (1, 1)) = (-3, 3).
  CHECK(make_attack(c)->share(AttackInput{init, local, true, local, prev,
                                          SmoothingWeights{0.5, 0.5, 2}, r}) == vec({-3, 3}));
  // lambda = 1: the reflection (1, 1) - (2, -1) = (-1, 2); shared and local average to (1, 1).
  c.lambda = 1.0;
  const Params s = make_attack(c)->share(
      AttackInput{init, local, true, local, prev, SmoothingWeights{0.5, 0.5, 2}, r});
  CHECK(s == vec({-1, 2}));
  CHECK((s + local) / 2 == prev);
  // Before any reply it reflects through the initial parameters: (0, 0) - ((3, 0) - 0).
  CHECK(make_attack(c)->share(AttackInput{init, local, false, local, prev,
                                          SmoothingWeights{1, 0, 1}, r}) == vec({-3, 0}));
}

TEST_CASE("noise: its own parameters + N(0, sigma^2) from the adversary's own stream") {
  AttackConfig c;
  c.name = "noise";
  c.params.set("adversary.sigma", 0.5);
  const Params own = Params::Constant(20000, 3.0);
  Rng r(5), same(5), other(6);
  const SmoothingWeights w{0.5, 0.5, 2};
  const Params a = make_attack(c)->share(AttackInput{own, own, true, own, own, w, r});
  const Params noise = a - own;
  // 20000 draws: the mean within 4 standard errors (4 * 0.5 / sqrt 20000 = 0.014) of 0, the
  // standard deviation within 2% of 0.5.
  CHECK(std::abs(noise.mean()) < 0.014);
  CHECK(std::sqrt((noise.array() - noise.mean()).square().mean()) ==
        doctest::Approx(0.5).epsilon(0.02));
  CHECK(make_attack(c)->share(AttackInput{own, own, true, own, own, w, same}) == a);
  CHECK(make_attack(c)->share(AttackInput{own, own, true, own, own, w, other}) != a);
}

TEST_CASE("random_action acts uniformly at random; reward_flip trains on -r") {
  const Scenario s = test::scenario_from("", {"federation.n_agents=2"});
  auto env = s.task->make(0);
  AttackConfig c;
  c.name = "random_action";
  auto ra = make_attack(c);
  const Policy* actor = ra->actor(*env);
  REQUIRE(actor != nullptr);
  // A policy that strongly prefers action 2 everywhere: the adversary still acts uniformly.
  auto own = make_policy(s.params, *env);
  for (Eigen::Index i = 2; i < own->num_params(); i += 4) own->params()[i] = 5.0;
  Eigen::VectorXd p;
  Rng rng(3);
  std::vector<long> count(4, 0);
  long steps = 0;
  for (int e = 0; e < 400; ++e) {
    Trajectory t;
    run_episode(*env, *actor, rng, false, 100, &t);
    for (const auto& tr : t) {
      actor->probabilities(tr.obs, p);
      CHECK(p == Eigen::VectorXd::Constant(4, 0.25));
      ++count[tr.action];
      ++steps;
    }
  }
  // Each action within 5 standard errors of 1/4.
  for (long k : count)
    CHECK(std::abs(static_cast<double>(k) / steps - 0.25) < 5 * std::sqrt(0.1875 / steps));
  // Who follows the server's replies: every attack that trains but OppositeGoal.
  for (const char* name : {"sign_flip", "noise", "random_action", "reward_flip"}) {
    CHECK(make_attack(AttackConfig{name})->trains());
    CHECK_FALSE(make_attack(AttackConfig{name})->keeps_own());
  }
  CHECK(make_attack(AttackConfig{"opposite_goal"})->keeps_own());
  // reward_flip: the REINFORCE gradient of the rewritten episode is minus the honest one.
  c.name = "reward_flip";
  auto rf = make_attack(c);
  CHECK(rf->trains());
  CHECK_FALSE(rf->keeps_own());
  Trajectory t;
  auto fresh = make_policy(s.params, *env);
  while (t.size() < 3) {
    t.clear();
    run_episode(*env, *fresh, rng, false, 100, &t);
  }
  Trajectory flipped = t;
  rf->rewrite(flipped, rng);
  for (std::size_t i = 0; i < t.size(); ++i) CHECK(flipped[i].reward == -t[i].reward);
  Learner learner(s.federation.learner);
  Params g, gf;
  learner.gradient(*fresh, t, g);
  learner.gradient(*fresh, flipped, gf);
  CHECK(g.norm() > 0);
  CHECK((g + gf).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("omniscient adversaries: the share is computed from the honest updates the server sees") {
  for (const char* rounds : {"sync", "async"}) {
    INFO(rounds);
    const Scenario s = test::scenario_from(
        "", {"federation.n_agents=5", "run.episodes=30", "adversary.agents=[0]",
             "adversary.attack=alie", "adversary.knowledge=omniscient", "adversary.alie_z=1.5",
             std::string("federation.rounds=") + rounds, "learner.lr=1.25",
             "network.model=analytic", "timing.step_time=[0.001, 0.001, 0.003, 0.002, 0.001]"});
    int checked = 0;
    run_once(s, {}, [&](Federation& fed) {
      fed.set_aggregation_hook([&](const AggregationView& v) {
        const bool computed_here =
            v.kind == AggregationKind::kRound ||
            (v.kind == AggregationKind::kAsync && v.replies.front().agent == 0);
        const Params* adv = nullptr;
        std::vector<const Params*> honest;
        for (const AggInput& x : v.inputs) {
          if (x.agent == 0)
            adv = x.theta;
          else
            honest.push_back(x.theta);
        }
        if (!computed_here || adv == nullptr || honest.empty()) return;
        const HonestView h = honest_view(honest);
        CHECK((*adv - (h.mean - 1.5 * h.std)).cwiseAbs().maxCoeff() < 1e-12);
        ++checked;
      });
    });
    CHECK(checked >= 29);
  }
  // ALIE with own knowledge is refused; an own-knowledge attack with omniscient knowledge too.
  CHECK(test::load_error("", {"adversary.agents=[0]", "adversary.attack=alie"}) ==
        "--set: adversary.attack: expected adversary.knowledge = \"omniscient\" with "
        "adversary.attack = \"alie\" (it needs the honest updates of the round), found "
        "adversary.knowledge = \"own\"");
  CHECK(test::load_error("", {"adversary.agents=[0]", "adversary.knowledge=omniscient"})
            .find("adversary.knowledge: expected adversary.knowledge = \"own\" with "
                  "adversary.attack = \"adaming\"") != std::string::npos);
  CHECK(test::load_error("", {"adversary.agents=[0]", "adversary.attack=ipm",
                              "adversary.knowledge=omniscient"}) == "");
}

TEST_CASE("every registered attack changes the run it is in; random_action acts uniformly in it") {
  const std::string base =
      "[run]\nepisodes = 150\neval_episodes = 20\n[federation]\nn_agents = 7\nalpha_t = 10\n"
      "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\", \"maze04\", \"maze05\", "
      "\"maze06\"]\n[learner]\nlr = 0.5\nnormalize_returns = true\n";
  const RunResult honest = run_once(test::scenario_from(base));
  CHECK(honest.train_win_ratio > 0.3);
  for (const std::string& name : attack_names()) {
    INFO(name);
    const AttackConfig probe{name};
    const bool omniscient = make_attack(probe)->knowledge_use() == KnowledgeUse::kOmniscient;
    const RunResult r = run_once(test::scenario_from(
        base, {"adversary.agents=[0]", "adversary.attack=" + name,
               std::string("adversary.knowledge=") + (omniscient ? "omniscient" : "own")}));
    CHECK(r.params_fingerprint != honest.params_fingerprint);
    if (name == "random_action") {
      // It trains on uniformly random actions: it almost never reaches its goal while training
      // (a uniform policy never did in 14000 episodes of these mazes), the honest agents do.
      CHECK(r.agents[0].train_win_ratio < 0.01);
      CHECK(r.train_win_ratio > 0.3);
    }
  }
}

TEST_CASE(
    "adversary.before_exchange = own: before its first exchange, the attack's honest mean is "
    "its own honestly trained parameters") {
  // Round 1 is every adversary's first share. The adversary's own parameters after one honest
  // episode are agent 0's update in the honest twin (same seed, same streams).
  const std::vector<std::string> base = {"federation.n_agents=4", "run.episodes=3",
                                         "learner.lr=1.25", "federation.init_value=0.25"};
  auto round1 = [&](std::vector<std::string> sets, int agent) {
    sets.insert(sets.end(), base.begin(), base.end());
    Params got;
    run_once(test::scenario_from("", sets), {}, [&](Federation& fed) {
      fed.set_aggregation_hook([&](const AggregationView& v) {
        for (const AggInput& x : v.inputs)
          if (v.round == 1 && x.agent == agent) got = *x.theta;
      });
    });
    return got;
  };
  const Params own = round1({}, 0);
  const Params initial = Params::Constant(own.size(), 0.25);
  REQUIRE(own.size() > 0);
  CHECK(own != initial);
  const std::vector<std::string> adv = {"adversary.agents=[0]", "adversary.lambda=2"};
  auto with = [&](const std::string& attack, const std::string& before) {
    std::vector<std::string> s = adv;
    s.push_back("adversary.attack=" + attack);
    s.push_back("adversary.before_exchange=" + before);
    return round1(s, 0);
  };
  // Default: nothing to recover, the initial parameters (SPEC 3), whatever the attack.
  CHECK(with("adaming", "initial") == initial);
  CHECK(with("random", "initial") == initial);
  // own: AdAMInG sends -lambda * own; Random a draw norm-matched to lambda * ||own||.
  CHECK((with("adaming", "own") + 2.0 * own).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(with("random", "own").norm() == doctest::Approx(2.0 * own.norm()).epsilon(1e-12));
  // OppositeGoal trains its own way: it shares its own (opposite) parameters scaled to
  // lambda * ||its own||, i.e. 2x them.
  const Params og = with("opposite_goal", "own");
  CHECK(og.norm() > 0.0);
  CHECK(og != initial);
}
