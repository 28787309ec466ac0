#include "agents/learner.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "agents/policy.hpp"
#include "engine/rng.hpp"

using namespace fedrl;

namespace {
double log_prob(const TabularSoftmaxPolicy& p, int s, int a) {
  Observation o;
  o.index = s;
  Eigen::VectorXd pr;
  p.probabilities(o, pr);
  return std::log(pr[a]);
}
double entropy(const TabularSoftmaxPolicy& p, int s) {
  Observation o;
  o.index = s;
  Eigen::VectorXd pr;
  p.probabilities(o, pr);
  double h = 0;
  for (int i = 0; i < pr.size(); ++i) h -= pr[i] * std::log(pr[i]);
  return h;
}
Learner adam_learner(double lr) {
  LearnerConfig c;
  c.optimizer = Optimizer::kAdam;
  c.learning_rate = lr;
  return Learner(c);
}
}  // namespace

TEST_CASE("discounted returns") {
  Trajectory t(3);
  t[0].reward = 1;
  t[1].reward = 0;
  t[2].reward = 2;
  const auto g = discounted_returns(t, 0.5);
  CHECK(g[2] == 2.0);
  CHECK(g[1] == 1.0);
  CHECK(g[0] == 1.5);
}

TEST_CASE("tabular softmax gradient matches finite differences (log-prob and entropy)") {
  TabularSoftmaxPolicy p(3, 4);
  Rng rng(2);
  for (Eigen::Index i = 0; i < p.num_params(); ++i) p.params()[i] = rng.normal();
  Observation o;
  o.index = 1;
  const double w = 0.7, ew = 0.3;
  Params grad = Params::Zero(p.num_params());
  p.accumulate_gradient(o, 2, w, ew, grad);
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < p.num_params(); ++i) {
    TabularSoftmaxPolicy q = p;
    q.params()[i] += h;
    const double up = w * log_prob(q, 1, 2) + ew * entropy(q, 1);
    q.params()[i] -= 2 * h;
    const double dn = w * log_prob(q, 1, 2) + ew * entropy(q, 1);
    CHECK(grad[i] == doctest::Approx((up - dn) / (2 * h)).epsilon(1e-6));
  }
  // Rows of other states are untouched.
  for (int b = 0; b < 4; ++b) CHECK(grad[b] == 0.0);
}

TEST_CASE("REINFORCE gradient on a visited state is G_t * (onehot(a) - pi)") {
  TabularSoftmaxPolicy p(2, 4);  // zero parameters: pi uniform
  LearnerConfig c;
  c.gamma = 1.0;
  Learner l(c);
  Trajectory t(1);
  t[0].obs.index = 0;
  t[0].action = 3;
  t[0].reward = 2.0;
  Params g;
  l.gradient(p, t, g);
  CHECK(g[0] == doctest::Approx(2.0 * -0.25));
  CHECK(g[3] == doctest::Approx(2.0 * 0.75));
  CHECK(g[4] == 0.0);
}

TEST_CASE("optimizers: sgd steps by lr * grad, adam's first step by lr * sign(grad)") {
  LearnerConfig c;
  c.optimizer = Optimizer::kSgd;
  c.learning_rate = 0.5;
  Learner sgd(c);
  Params theta = Params::Zero(3);
  Params g(3);
  g << 1.0, -2.0, 0.0;
  sgd.apply(theta, g);
  CHECK(theta[0] == 0.5);
  CHECK(theta[1] == -1.0);
  CHECK(theta[2] == 0.0);

  c.optimizer = Optimizer::kAdam;
  c.learning_rate = 0.1;
  Learner adam(c);
  theta = Params::Zero(3);
  adam.apply(theta, g);
  CHECK(theta[0] == doctest::Approx(0.1));
  CHECK(theta[1] == doctest::Approx(-0.1));
  CHECK(theta[2] == 0.0);
  // State persists: a second identical gradient steps by lr again (bias-corrected).
  adam.apply(theta, g);
  CHECK(theta[0] == doctest::Approx(0.2));
}

TEST_CASE("adam: a coordinate first reached late starts from m = v = 0; unreached ones add +0") {
  // lr 0.1, betas 0.9 / 0.999. Step 1, g = (1, 0, 0): theta0 += 0.1 (bias-corrected sign).
  // Step 2, g = (0, 0, 3): theta0: m = 0.09, v = 0.000999, m^ = 0.09 / 0.19, v^ = 0.000999 /
  // 0.001999, += 0.1 * 0.473684 / 0.706929 = 0.0670058. theta2, reached at step 2 with m = v = 0:
  // m = 0.3, v = 0.009, m^ = 0.3 / 0.19 = 1.578947, v^ = 0.009 / 0.001999 = 4.502251, += 0.1 *
  // 1.578947 / 2.121851 = 0.0744137. theta1 is never reached: its step is lr * (+0 / c1) / (0 +
  // eps) = +0 each time, which turns -0 into +0 and leaves every other value as it is.
  Learner adam = adam_learner(0.1);
  Params theta(3);
  theta << 1.5, -0.0, 2.0;
  Params g(3);
  g << 1.0, 0.0, 0.0;
  adam.apply(theta, g);
  CHECK(theta[0] == doctest::Approx(1.6));
  CHECK(theta[2] == 2.0);
  g << 0.0, 0.0, 3.0;
  adam.apply(theta, g);
  CHECK(theta[0] == doctest::Approx(1.6670058).epsilon(1e-7));
  CHECK(theta[1] == 0.0);
  CHECK_FALSE(std::signbit(theta[1]));
  CHECK(theta[2] == doctest::Approx(2.0744137).epsilon(1e-7));
}

TEST_CASE("adam over blocks of coordinates: a reached block's unreached ones add +0 too") {
  // Nine coordinates: blocks {0..3}, {4..7} and the partial {8}. Step 1 reaches coordinate 1
  // (g = -2) and 8 (g = 0.5): each moves by lr * sign(g) = -+0.1 (first bias-corrected step).
  // Every other coordinate adds +0 whether its block was reached (0, 2, 3) or not (4..7):
  // -0 turns into +0, other values stay. Step 2 with g = 0 everywhere: 1 and 8 keep moving by
  // their momentum (m = 0.9 m1, v = 0.999 v1: 1 moves by 0.1 * (0.18/0.19) / sqrt(0.003996 /
  // 0.001999) = 0.0670058 in its sign), the rest stay.
  Learner adam = adam_learner(0.1);
  Params theta(9);
  theta << -0.0, 1.0, 2.5, -0.0, -0.0, 3.0, -4.0, -0.0, 7.0;
  Params g = Params::Zero(9);
  g[1] = -2.0;
  g[8] = 0.5;
  adam.apply(theta, g);
  CHECK(theta[1] == doctest::Approx(0.9));
  CHECK(theta[8] == doctest::Approx(7.1));
  for (int i : {0, 3, 4, 7}) {
    CHECK(theta[i] == 0.0);
    CHECK_FALSE(std::signbit(theta[i]));
  }
  CHECK(theta[2] == 2.5);
  CHECK(theta[5] == 3.0);
  CHECK(theta[6] == -4.0);
  adam.apply(theta, Params::Zero(9));
  CHECK(theta[1] == doctest::Approx(0.9 - 0.0670058).epsilon(1e-7));
  CHECK(theta[8] == doctest::Approx(7.1 + 0.0670058).epsilon(1e-7));
  CHECK(theta[2] == 2.5);
  CHECK(theta[6] == -4.0);
}

TEST_CASE("the gradient from recorded probabilities: the same bits, and the recorded ones used") {
  TabularSoftmaxPolicy p(5, 4);
  Rng rng(3);
  for (Eigen::Index i = 0; i < p.num_params(); ++i) p.params()[i] = rng.normal();
  LearnerConfig c;
  c.gamma = 0.9;
  c.entropy = 0.05;
  Learner l(c);
  Trajectory t;
  std::vector<double> probs;
  for (int s : {2, 4, 2, 0}) {  // state 2 twice
    t.push_back(Transition{Observation{}, s % 4, 0.5 * s - 1.0});
    t.back().obs.index = s;
    Eigen::VectorXd pr;
    p.probabilities(t.back().obs, pr);
    probs.insert(probs.end(), pr.data(), pr.data() + pr.size());
  }
  Params recomputed, recorded;
  l.gradient(p, t, recomputed);
  l.gradient(p, t, recorded, &probs);
  REQUIRE(recorded.size() == recomputed.size());
  for (Eigen::Index i = 0; i < recorded.size(); ++i) CHECK(recorded[i] == recomputed[i]);
  // Probabilities other than the policy's are what the gradient then uses: with uniform ones
  // and no entropy, the one-step trajectory (state 1, action 3, reward 2) gives 2 * (onehot - 1/4).
  c.entropy = 0.0;
  Learner plain(c);
  Trajectory one(1);
  one[0].obs.index = 1;
  one[0].action = 3;
  one[0].reward = 2.0;
  const std::vector<double> uniform(4, 0.25);
  Params g;
  plain.gradient(p, one, g, &uniform);
  CHECK(g[4] == -0.5);
  CHECK(g[5] == -0.5);
  CHECK(g[6] == -0.5);
  CHECK(g[7] == 1.5);
  CHECK(g[0] == 0.0);
}

TEST_CASE("gradient clipping by global norm") {
  LearnerConfig c;
  c.optimizer = Optimizer::kSgd;
  c.learning_rate = 1.0;
  c.clip_norm = 1.0;
  Learner l(c);
  Params theta = Params::Zero(2);
  Params g(2);
  g << 3.0, 4.0;
  l.apply(theta, g);
  CHECK(theta[0] == doctest::Approx(0.6));
  CHECK(theta[1] == doctest::Approx(0.8));
}

TEST_CASE("normalised returns have zero mean and unit variance") {
  TabularSoftmaxPolicy p(1, 2);
  LearnerConfig c;
  c.gamma = 0.0;
  c.normalize_returns = true;
  Learner l(c);
  Trajectory t(2);
  for (auto& x : t) {
    x.obs.index = 0;
    x.action = 0;
  }
  t[0].reward = 5;
  t[1].reward = 1;
  Params g;
  l.gradient(p, t, g);
  // Normalised returns are +1 and -1: the two contributions cancel.
  CHECK(std::abs(g[0]) < 1e-6);
}

TEST_CASE("softmax is stable and defined for overflowing parameters") {
  double out[3];
  const double big[3] = {1000.0, 999.0, -1000.0};
  softmax(big, 3, out);
  CHECK(out[0] == doctest::Approx(1.0 / (1.0 + std::exp(-1.0))));
  CHECK(out[2] == 0.0);
  const double inf = std::numeric_limits<double>::infinity();
  const double x1[3] = {inf, inf, 0.0};
  softmax(x1, 3, out);
  CHECK(out[0] == 0.5);
  CHECK(out[2] == 0.0);
  const double x2[3] = {std::nan(""), 1.0, 2.0};
  softmax(x2, 3, out);
  CHECK(out[1] == doctest::Approx(1.0 / 3));
  const double x3[2] = {-inf, -inf};
  softmax(x3, 2, out);
  CHECK(out[0] == 0.5);
}
