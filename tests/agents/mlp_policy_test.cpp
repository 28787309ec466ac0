// MlpPolicy: its config and layout, the documented forward pass against a plain re-implementation,
// hand-worked values, gradients against central finite differences and the batch methods against
// the per-step ones (mlp_sampling_test.cpp: initialisation, sampling, the learner's use).
#include <doctest/doctest.h>

#include "agents/mlp_util.hpp"

using namespace fedrl;
using namespace fedrl::mlptest;

TEST_CASE("mlp: config, layout and parameter count") {
  MlpConfig c;  // FedPG-BR's CartPole net
  CHECK(c.obs_dim == 4);
  CHECK(c.hidden == std::vector<int>{16, 16});
  CHECK(c.activation == MlpActivation::kRelu);
  CHECK(c.output_tanh);
  CHECK(c.actions == 2);
  MlpPolicy p(c);
  CHECK(p.name() == "mlp");
  CHECK(p.num_params() == 386);
  CHECK(p.weight_offset(0) == 0);
  CHECK(p.bias_offset(0) == 64);
  CHECK(p.weight_offset(1) == 80);
  CHECK(p.bias_offset(1) == 336);
  CHECK(p.weight_offset(2) == 352);
  CHECK(p.bias_offset(2) == 384);
  CHECK(p.log_std_offset() == 386);
  CHECK(p.forward_macs() == 4 * 16 + 16 * 16 + 16 * 2);
  CHECK(p.action_dim() == 0);
  CHECK_FALSE(p.continuous());

  MlpPolicy g(gaussian(3, {8}, MlpActivation::kRelu, false, 1));
  CHECK(g.num_params() == 42);
  CHECK(g.bias_offset(0) == 24);
  CHECK(g.weight_offset(1) == 32);
  CHECK(g.bias_offset(1) == 40);
  CHECK(g.log_std_offset() == 41);
  CHECK(g.action_dim() == 1);
  CHECK(g.continuous());
  CHECK(g.num_actions() == 0);

  MlpPolicy lin(discrete(3, {}, MlpActivation::kTanh, false, 5));
  CHECK(lin.num_params() == 3 * 5 + 5);
  CHECK(lin.forward_macs() == 15);
}

TEST_CASE("mlp: a config it cannot build is rejected") {
  MlpConfig c;
  c.obs_dim = 0;
  CHECK_THROWS_AS(MlpPolicy{c}, std::invalid_argument);
  c = MlpConfig{};
  c.hidden = {16, 0};
  CHECK_THROWS_AS(MlpPolicy{c}, std::invalid_argument);
  c = MlpConfig{};
  c.action_dim = 1;  // both heads
  CHECK_THROWS_AS(MlpPolicy{c}, std::invalid_argument);
  c.actions = 0;
  c.action_dim = 0;  // neither
  CHECK_THROWS_AS(MlpPolicy{c}, std::invalid_argument);
  c.actions = -1;
  CHECK_THROWS_AS(MlpPolicy{c}, std::invalid_argument);
  CHECK(parse_mlp_activation("relu") == MlpActivation::kRelu);
  CHECK(parse_mlp_activation("tanh") == MlpActivation::kTanh);
  CHECK_THROWS_AS(parse_mlp_activation("sigmoid"), std::invalid_argument);
  CHECK(std::string(to_string(MlpActivation::kTanh)) == "tanh");
}

TEST_CASE("mlp: the forward pass is the documented one") {
  for (const MlpConfig& c : {MlpConfig{}, discrete(5, {7, 6}, MlpActivation::kTanh, false, 3),
                             discrete(3, {}, MlpActivation::kRelu, true, 4),
                             discrete(9, {13}, MlpActivation::kRelu, false, 6)}) {
    MlpPolicy p(c);
    randomize(p, 5, 0.8);
    Rng rng(11);
    for (int k = 0; k < 20; ++k) {
      const Observation o = random_obs(c.obs_dim, rng);
      const std::vector<double> want = softmax_of(reference_output(c, p.params(), o));
      Eigen::VectorXd pr;
      p.probabilities(o, pr);
      REQUIRE(pr.size() == c.actions);
      for (int b = 0; b < c.actions; ++b) {
        CHECK(std::abs(pr[b] - want[b]) <= 1e-14);
        CHECK(std::abs(p.log_prob(o, b) - std::log(want[b])) <= 1e-13);
      }
    }
  }
  for (const MlpConfig& c : {gaussian(3, {8}, MlpActivation::kRelu, false, 1),
                             gaussian(4, {6, 5}, MlpActivation::kTanh, true, 2)}) {
    MlpPolicy p(c);
    randomize(p, 6, 0.8);
    Rng rng(12);
    for (int k = 0; k < 20; ++k) {
      const Observation o = random_obs(c.obs_dim, rng);
      const std::vector<double> want = reference_output(c, p.params(), o);
      std::vector<double> mu(static_cast<std::size_t>(c.action_dim));
      p.mean_action(o, mu.data());
      std::vector<double> a;
      double lp = 0;
      for (int d = 0; d < c.action_dim; ++d) {
        CHECK(std::abs(mu[d] - want[d]) <= 1e-14);
        a.push_back(rng.normal());
        const double ls = p.params()[p.log_std_offset() + d];
        const double u = (a[d] - want[d]) / std::exp(ls);
        lp += -0.5 * u * u - ls - kHalfLog2Pi;
      }
      CHECK(std::abs(p.log_prob_continuous(o, a.data()) - lp) <= 1e-13);
    }
  }
}

// A linear categorical policy worked by hand: obs_dim 2, no hidden layer, 2 actions, no tanh.
// W = [[1, 2], [-1, 0.5]], b = [0.5, -0.5], s = (1, -1):
//   y = W s + b = (1 - 2 + 0.5, -1 - 0.5 - 0.5) = (-0.5, -2),
//   p_0 = 1 / (1 + e^-1.5) = 0.8175744761936437, p_1 = 0.18242552380635635,
//   log p_1 = -1.5 - log(1 + e^-1.5) = -1.7014132779827524.
// The gradient of log p_1: dJ/dy = onehot(1) - p = (-p_0, p_0); dJ/dW = dJ/dy s^T =
// [[-p_0, p_0], [p_0, -p_0]], dJ/db = (-p_0, p_0).
// The entropy H = -(p_0 log p_0 + p_1 log p_1) = 0.47505156369228696 and
// dH/dy_b = -p_b (log p_b + H) = (-0.22371967810549928, +0.22371967810549928).
TEST_CASE("mlp: a categorical policy worked by hand") {
  MlpPolicy p(discrete(2, {}, MlpActivation::kRelu, false, 2));
  REQUIRE(p.num_params() == 6);
  p.params() << 1, 2, -1, 0.5, 0.5, -0.5;
  Observation o;
  o.features = {1.0f, -1.0f};
  const double p0 = 1.0 / (1.0 + std::exp(-1.5)), p1 = 1.0 - p0;
  Eigen::VectorXd pr;
  p.probabilities(o, pr);
  CHECK(std::abs(pr[0] - 0.8175744761936437) <= 1e-12);
  CHECK(std::abs(pr[0] - p0) <= 1e-15);
  CHECK(std::abs(pr[1] - 0.18242552380635635) <= 1e-12);
  CHECK(std::abs(p.log_prob(o, 1) - (-1.7014132779827524)) <= 1e-12);
  CHECK(std::abs(p.log_prob(o, 1) - (-1.5 - std::log1p(std::exp(-1.5)))) <= 1e-15);
  CHECK(p.greedy_action(o) == 0);

  Params g = gradient(p, o, 1, 1.0, 0.0);
  Params want(6);
  want << -p0, p0, p0, -p0, -p0, p0;
  CHECK((g - want).cwiseAbs().maxCoeff() <= 1e-12);

  // The entropy alone (weight 0, entropy weight 1): dJ/dy = dH/dy = (-e, e), times (s, 1).
  const double h = -(p0 * std::log(p0) + p1 * std::log(p1));
  CHECK(std::abs(h - 0.47505156369228696) <= 1e-12);
  const double e = p0 * (std::log(p0) + h);
  CHECK(std::abs(e - 0.22371967810549928) <= 1e-12);
  g = gradient(p, o, 1, 0.0, 1.0);
  want << -e, e, e, -e, -e, e;
  CHECK((g - want).cwiseAbs().maxCoeff() <= 1e-12);
}

// A 1-d Gaussian policy worked by hand: obs_dim 1, no hidden layer, mean mu = w x + b, log-std s.
// w = 0.5, b = -0.25, s = -0.5, x = 2, a = 1.25: mu = 0.75, sigma = e^-0.5,
//   u = (a - mu) / sigma = 0.5 e^0.5 = 0.8243606353500641, u^2 = e / 4,
//   log pi = -u^2 / 2 - s - log(2 pi) / 2 = -e/8 + 0.5 - 0.9189385332046727 = -0.7587237617620534.
// Gradient of log pi: dmu = u / sigma = e / 2, so dw = dmu x = e = 2.718281828459045,
//   db = e / 2, ds = u^2 - 1 = e / 4 - 1 = -0.3204295428852386.
TEST_CASE("mlp: a Gaussian policy worked by hand") {
  MlpPolicy p(gaussian(1, {}, MlpActivation::kRelu, false, 1));
  REQUIRE(p.num_params() == 3);
  p.params() << 0.5, -0.25, -0.5;
  Observation o;
  o.features = {2.0f};
  double mu = 0;
  p.mean_action(o, &mu);
  CHECK(mu == 0.75);
  const double a = 1.25;
  CHECK(std::abs(p.log_prob_continuous(o, &a) - (-0.7587237617620534)) <= 1e-12);
  CHECK(std::abs(p.log_prob_continuous(o, &a) - (-M_E / 8 + 0.5 - 0.5 * std::log(2 * M_PI))) <=
        1e-15);
  Params g = Params::Zero(3);
  p.accumulate_gradient_continuous(o, &a, 1.0, g);
  CHECK(std::abs(g[0] - 2.718281828459045) <= 1e-12);
  CHECK(std::abs(g[1] - M_E / 2) <= 1e-12);
  CHECK(std::abs(g[2] - (-0.3204295428852386)) <= 1e-12);
  // With a tanh on the mean: mu = tanh(0.75), and dmu/dz = 1 - mu^2 scales dw and db.
  MlpConfig c = p.config();
  c.output_tanh = true;
  MlpPolicy t(c);
  t.params() = p.params();
  t.mean_action(o, &mu);
  CHECK(mu == std::tanh(0.75));
  const double ut = (a - mu) / std::exp(-0.5);
  g.setZero();
  t.accumulate_gradient_continuous(o, &a, 1.0, g);
  CHECK(std::abs(g[0] - ut / std::exp(-0.5) * (1 - mu * mu) * 2) <= 1e-12);
  CHECK(std::abs(g[2] - (ut * ut - 1)) <= 1e-12);
}

// Central differences: J is smooth at the sampled points (each is checked to be at least 1e-3
// from a ReLU kink), so with step h = 1e-5 the error of (J(t + h) - J(t - h)) / 2h is about
// h^2/6 |J'''| + eps |J| / h, some 1e-10 here (|J'''| and |J| are O(1-10) for these nets and
// parameters); relative to max(|g_i|, 1e-3 |g|_inf) >= 1e-4 that is 1e-6 at the worst. The
// largest errors observed are 1e-9 (linear) to 1e-7 (two tanh layers); a wrong derivative
// anywhere gives an error of order 1.
TEST_CASE("mlp: categorical log-probability and entropy gradients match finite differences") {
  CHECK(discrete_fd_worst(discrete(3, {}, MlpActivation::kRelu, false, 4), 1.0) < 1e-6);
  CHECK(discrete_fd_worst(MlpConfig{}, 0.8) < 1e-6);  // 4-16-16-2, relu, tanh logits
  CHECK(discrete_fd_worst(discrete(5, {7, 6}, MlpActivation::kTanh, false, 3), 0.8) < 1e-6);
  CHECK(discrete_fd_worst(discrete(5, {7, 6}, MlpActivation::kTanh, true, 3), 0.8) < 1e-6);
  CHECK(discrete_fd_worst(discrete(6, {9}, MlpActivation::kRelu, false, 5), 0.8) < 1e-6);
}

TEST_CASE("mlp: Gaussian log-density gradients match finite differences") {
  CHECK(gaussian_fd_worst(gaussian(3, {8}, MlpActivation::kRelu, false, 1), 0.8) < 1e-6);
  CHECK(gaussian_fd_worst(gaussian(3, {8}, MlpActivation::kTanh, true, 1), 0.8) < 1e-6);
  CHECK(gaussian_fd_worst(gaussian(4, {6, 5}, MlpActivation::kTanh, true, 2), 0.8) < 1e-6);
  CHECK(gaussian_fd_worst(gaussian(4, {6, 5}, MlpActivation::kRelu, false, 2), 0.8) < 1e-6);
  CHECK(gaussian_fd_worst(gaussian(2, {}, MlpActivation::kRelu, false, 3), 1.0) < 1e-6);
}

TEST_CASE("mlp: the batch gradient is the sum of the per-step gradients") {
  // 300 rows: two full blocks of kBatchBlock = 128 and one of 44 (five 8-step chunks and 4 more).
  static_assert(MlpPolicy::kBatchBlock == 128);
  for (int rows : {0, 1, 5, 8, 128, 300}) {
    CAPTURE(rows);
    for (const MlpConfig& c : {MlpConfig{}, discrete(3, {}, MlpActivation::kRelu, false, 4),
                               discrete(5, {7, 6, 3}, MlpActivation::kTanh, true, 3)}) {
      MlpPolicy p(c);
      randomize(p, 7, 0.8);
      const Steps s = random_steps(p, rows, 13);
      check_batch_gradient(p, s, 0.0);
      check_batch_gradient(p, s, 0.3);
      check_batch_log_probs(p, s);
    }
    for (const MlpConfig& c : {gaussian(3, {8}, MlpActivation::kRelu, false, 1),
                               gaussian(4, {6, 5}, MlpActivation::kTanh, true, 2),
                               gaussian(3, {64, 64}, MlpActivation::kRelu, false, 1)}) {
      MlpPolicy p(c);
      randomize(p, 8, 0.5);
      const Steps s = random_steps(p, rows, 14);
      check_batch_gradient(p, s, 0.0);
      check_batch_log_probs(p, s);
    }
  }
}

TEST_CASE("mlp: batch methods evaluate at another parameter vector") {
  MlpPolicy p(MlpConfig{});
  MlpPolicy q(MlpConfig{});
  randomize(q, 21, 0.8);  // theta_0 of FedPG-BR's importance weights
  const Steps s = random_steps(p, 50, 15);
  std::vector<double> lp(50), lq(50);
  p.batch_log_probs(q.params(), s.rows.data(), s.actions.data(), 50, lp.data());
  q.batch_log_probs(s.rows.data(), s.actions.data(), 50, lq.data());
  CHECK(lp == lq);
  Params gp = Params::Zero(p.num_params()), gq = gp;
  p.accumulate_batch_gradient(q.params(), s.rows.data(), s.actions.data(), s.weights.data(), 50,
                              0.0, gp);
  q.accumulate_batch_gradient(s.rows.data(), s.actions.data(), s.weights.data(), 50, 0.0, gq);
  CHECK(gp == gq);

  MlpPolicy gpol(gaussian(3, {8}, MlpActivation::kRelu, false, 1));
  MlpPolicy gq2 = gpol;
  randomize(gq2, 22, 0.8);
  const Steps t = random_steps(gpol, 40, 16);
  std::vector<double> ga(40), gb(40);
  gpol.batch_log_probs_continuous(gq2.params(), t.rows.data(), t.cont.data(), 40, ga.data());
  gq2.batch_log_probs_continuous(t.rows.data(), t.cont.data(), 40, gb.data());
  CHECK(ga == gb);
  Params g1 = Params::Zero(gpol.num_params()), g2 = g1;
  gpol.accumulate_batch_gradient_continuous(gq2.params(), t.rows.data(), t.cont.data(),
                                            t.weights.data(), 40, g1);
  gq2.accumulate_batch_gradient_continuous(t.rows.data(), t.cont.data(), t.weights.data(), 40, g2);
  CHECK(g1 == g2);
}
