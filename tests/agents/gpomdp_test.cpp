// GPOMDP over a batch of episodes (Learner::batch_gradient, update_batch): the mean of the
// episodes' gradients, worked by hand on a tabular policy and on a one-parameter Gaussian policy;
// a batch of one is the per-episode gradient, bit for bit.
#include <doctest/doctest.h>

#include <cmath>

#include "agents/learner.hpp"
#include "agents/mlp_policy.hpp"
#include "agents/policy.hpp"

using namespace fedrl;

namespace {
Transition step(int state, int action, double reward) {
  Transition t{Observation{}, action, reward};
  t.obs.index = state;
  return t;
}
}  // namespace

TEST_CASE("gpomdp: a batch's gradient is the mean of its episodes' gradients (tabular, by hand)") {
  // theta = 0, 2 actions: pi = (0.5, 0.5) everywhere. Episode 1: state 0, action 0, reward 1:
  // 1 * (onehot(0) - pi) = (0.5, -0.5) on row 0. Episode 2: state 0, action 1, reward 3:
  // 3 * (onehot(1) - pi) = (-1.5, 1.5). The batch: their mean, (-0.5, 0.5); row 1 untouched.
  TabularSoftmaxPolicy pol(2, 2);
  LearnerConfig c;
  c.gamma = 0.9;
  Learner learner(c);
  const std::vector<Trajectory> batch = {{step(0, 0, 1.0)}, {step(0, 1, 3.0)}};
  Params g;
  learner.batch_gradient(pol, batch, g);
  REQUIRE(g.size() == 4);
  CHECK(g[0] == -0.5);
  CHECK(g[1] == 0.5);
  CHECK(g[2] == 0.0);
  CHECK(g[3] == 0.0);
  // Returns-to-go: a two-step episode (state 0 action 0 r 1, state 1 action 1 r 2), gamma 0.9:
  // G_0 = 1 + 0.9 * 2 = 2.8 on row 0, G_1 = 2 on row 1.
  Params h;
  learner.batch_gradient(pol, {{step(0, 0, 1.0), step(1, 1, 2.0)}}, h);
  CHECK(h[0] == doctest::Approx(1.4).epsilon(1e-15));
  CHECK(h[1] == doctest::Approx(-1.4).epsilon(1e-15));
  CHECK(h[2] == -1.0);
  CHECK(h[3] == 1.0);
}

TEST_CASE("gpomdp: a batch of one is the episode's gradient, bit for bit, and one update") {
  TabularSoftmaxPolicy pol(3, 4);
  for (Eigen::Index i = 0; i < pol.num_params(); ++i)
    pol.params()[i] = 0.1 * static_cast<double>(i % 5);
  LearnerConfig c;
  c.gamma = 0.95;
  c.normalize_returns = true;
  c.entropy = 0.3;
  const Trajectory traj = {step(0, 1, 0.5), step(2, 3, -1.0), step(1, 0, 2.0)};
  Learner a(c), b(c);
  Params g1, g2;
  a.gradient(pol, traj, g1);
  a.batch_gradient(pol, {traj}, g2);
  CHECK(g1 == g2);
  TabularSoftmaxPolicy p1 = pol, p2 = pol;
  a.update(p1, traj);
  b.update_batch(p2, {traj});
  CHECK(p1.params() == p2.params());
}

TEST_CASE("gpomdp: a Gaussian policy's update, by hand") {
  // A linear 1-d Gaussian: mean = w x + b (no hidden layer, no tanh), log_std s = 0: sigma = 1.
  // One step, x = 2, action a = 1.5, reward 2 (one-step return 2). With w = 0.25, b = 0.0:
  // mu = 0.5, u = (a - mu) / sigma = 1; dlog pi/dmu = u / sigma = 1, so dJ/dw = 2 * 1 * x = 4,
  // dJ/db = 2, dJ/ds = 2 * (u^2 - 1) = 0. A batch of this step and one with a = 0.5 (u = 0):
  // the mean, (2, 1, -1): dJ/ds there is 2 * (0 - 1) = -2, halved.
  MlpConfig m;
  m.obs_dim = 1;
  m.hidden = {};
  m.output_tanh = false;
  m.actions = 0;
  m.action_dim = 1;
  MlpPolicy pol(m);
  pol.params() << 0.25, 0.0, 0.0;  // W, b, log_std
  LearnerConfig c;
  Learner learner(c);
  auto one = [](double a) {
    Transition t{Observation{}, -1, 2.0};
    t.obs.features = {2.0f};
    t.value[0] = a;
    return Trajectory{t};
  };
  Params g;
  learner.batch_gradient(pol, {one(1.5)}, g);
  CHECK(g[0] == doctest::Approx(4.0).epsilon(1e-14));
  CHECK(g[1] == doctest::Approx(2.0).epsilon(1e-14));
  CHECK(std::abs(g[2]) < 1e-14);
  learner.batch_gradient(pol, {one(1.5), one(0.5)}, g);
  CHECK(g[0] == doctest::Approx(2.0).epsilon(1e-14));
  CHECK(g[1] == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(g[2] == doctest::Approx(-1.0).epsilon(1e-14));
}
