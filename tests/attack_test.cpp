#include "agents/attack.hpp"

#include <doctest/doctest.h>

#include "agents/federation.hpp"
#include "engine/rng.hpp"
#include "engine/simulation.hpp"
#include "scenarios/runner.hpp"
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
  // Before any exchange every attack sends the initial parameters.
  for (const auto& name : attack_names()) {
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
  c.sigma = 0.5;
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
