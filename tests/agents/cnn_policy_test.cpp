#include "agents/cnn_policy.hpp"

#include <doctest/doctest.h>

#include <cmath>

#include "engine/rng.hpp"

using namespace fedrl;

namespace {
Observation random_image(int h, int w, std::uint64_t seed) {
  Rng rng(seed);
  Observation o;
  for (int i = 0; i < h * w; ++i) o.features.push_back(static_cast<float>(rng.uniform()));
  return o;
}

// J(theta) = weight * log pi(a|s) + entropy_weight * H(pi(.|s)).
double objective(const CnnPolicy& p, const Observation& o, int a, double weight, double ent) {
  Eigen::VectorXd pr;
  p.probabilities(o, pr);
  double h = 0;
  for (int b = 0; b < pr.size(); ++b) h -= pr[b] * std::log(pr[b]);
  return weight * std::log(pr[a]) + ent * h;
}

// Compares accumulate_gradient with central differences on every parameter; returns the
// largest relative error (over components with |g| large enough to compare).
double max_gradient_error(CnnPolicy& p, const Observation& o, int a, double weight, double ent) {
  Params g = Params::Zero(p.num_params());
  p.accumulate_gradient(o, a, weight, ent, g);
  double worst = 0;
  const double eps = 1e-6;
  for (Eigen::Index i = 0; i < p.num_params(); ++i) {
    const double keep = p.params()[i];
    p.params()[i] = keep + eps;
    const double up = objective(p, o, a, weight, ent);
    p.params()[i] = keep - eps;
    const double down = objective(p, o, a, weight, ent);
    p.params()[i] = keep;
    const double fd = (up - down) / (2 * eps);
    const double err = std::abs(fd - g[i]) / std::max(1e-4, std::abs(fd) + std::abs(g[i]));
    worst = std::max(worst, err);
  }
  return worst;
}

CnnConfig small_config() {
  CnnConfig c;
  c.in_height = 9;
  c.in_width = 16;
  c.conv = {{3, 5, 2, false}, {4, 3, 1, true}, {4, 3, 1, false}};
  c.hidden = 8;
  c.output_gain = 1.0;  // a peaked policy, so both gradient parts are far from zero
  return c;
}
}  // namespace

TEST_CASE("cnn: shapes, parameter count and a proper distribution") {
  CnnConfig c;  // 18 x 32: conv 5/2 -> 4x9x16, conv 3 + pool -> 8x4x8, conv 3 + pool -> 8x2x4
  CnnPolicy p(c);
  const long expected =
      (4 * 25 + 4) + (8 * 4 * 9 + 8) + (8 * 8 * 9 + 8) + (32 * 64 + 32) + (25 * 32 + 25);
  CHECK(p.num_params() == expected);
  Eigen::VectorXd pr;
  p.probabilities(random_image(18, 32, 1), pr);
  CHECK(pr.size() == 25);
  CHECK(pr.sum() == doctest::Approx(1.0));
  // The default output gain gives a near-uniform initial policy.
  CHECK(pr.maxCoeff() < 1.5 / 25);
  CHECK(pr.minCoeff() > 0.5 / 25);
}

TEST_CASE("cnn: deterministic initialisation, identical for equal seeds") {
  CnnConfig c;
  CnnPolicy a(c), b(c);
  CHECK(a.params() == b.params());
  CHECK(a.params().norm() > 0);
  c.init_seed = 2;
  CnnPolicy d(c);
  CHECK(a.params() != d.params());
  // Biases start at zero; weights are within the He bound.
  CHECK(a.params()[100] == 0.0);  // first conv layer's first bias (after 4 x 25 weights)
  CHECK(a.params().head(100).cwiseAbs().maxCoeff() <= std::sqrt(6.0 / 25));
}

TEST_CASE("cnn: log-probability gradient matches finite differences") {
  CnnPolicy p(small_config());
  const Observation o = random_image(9, 16, 7);
  for (int a : {0, 7, 24}) CHECK(max_gradient_error(p, o, a, 1.0, 0.0) < 1e-4);
  CHECK(max_gradient_error(p, o, 3, -2.5, 0.0) < 1e-4);
}

TEST_CASE("cnn: entropy gradient matches finite differences") {
  CnnPolicy p(small_config());
  const Observation o = random_image(9, 16, 8);
  CHECK(max_gradient_error(p, o, 0, 0.0, 1.0) < 1e-4);
  CHECK(max_gradient_error(p, o, 5, 0.7, 0.5) < 1e-4);
}

TEST_CASE("cnn: gradient accumulates and a step along it raises log pi") {
  CnnPolicy p(small_config());
  const Observation o = random_image(9, 16, 9);
  Params g1 = Params::Zero(p.num_params());
  p.accumulate_gradient(o, 4, 1.0, 0.0, g1);
  Params g2 = g1;
  p.accumulate_gradient(o, 4, 1.0, 0.0, g2);
  CHECK((g2 - 2 * g1).norm() < 1e-12 * g1.norm());
  const double before = objective(p, o, 4, 1.0, 0.0);
  p.params() += 1e-3 * g1;
  CHECK(objective(p, o, 4, 1.0, 0.0) > before);
}

TEST_CASE("cnn: an image too small for the layers is rejected") {
  CnnConfig c;
  c.in_height = 4;
  c.in_width = 4;
  CHECK_THROWS_AS(CnnPolicy{c}, std::invalid_argument);
}
