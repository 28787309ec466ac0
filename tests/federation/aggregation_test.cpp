#include "federation/aggregation.hpp"

#include <doctest/doctest.h>

#include <algorithm>

#include "engine/rng.hpp"

using namespace fedrl;

TEST_CASE("alpha schedules: linear decays from 1 to 1/m at round t; constant is 1/m") {
  for (int m : {2, 3, 5, 12}) {
    for (long k : {0L, 1L, 10L, 50L, 99L, 100L, 1000L}) {
      for (const char* sched : {"linear", "constant"}) {
        const SmoothingWeights w = smoothing_weights(sched, k, 100, m);
        CHECK(w.alpha >= 1.0 / m - 1e-15);
        CHECK(w.alpha <= 1.0);
        CHECK(w.beta >= 0.0);
        CHECK(w.alpha + (m - 1) * w.beta == doctest::Approx(1.0).epsilon(1e-14));
      }
    }
    CHECK(smoothing_weights("linear", 0, 100, m).alpha == 1.0);
    CHECK(smoothing_weights("linear", 50, 100, m).alpha ==
          doctest::Approx(1.0 - (1.0 - 1.0 / m) * 0.5));
    CHECK(smoothing_weights("linear", 100, 100, m).alpha == doctest::Approx(1.0 / m));
    CHECK(smoothing_weights("linear", 5000, 100, m).alpha == doctest::Approx(1.0 / m));
    CHECK(smoothing_weights("constant", 1, 100, m).alpha == doctest::Approx(1.0 / m));
  }
  const SmoothingWeights one = smoothing_weights("constant", 3, 100, 1);
  CHECK(one.alpha == 1.0);
  CHECK(one.beta == 0.0);
}

TEST_CASE("a tiny alpha_t: k / t would overflow, alpha is at its floor and finite") {
  // alpha_min = 1: the floor is 1 and (1 - floor) * (k / t) was 0 * inf = NaN.
  for (long k : {1L, 2L, 1000L}) {
    const SmoothingWeights w = smoothing_weights("linear", k, 1e-310, 12, 1.0);
    CHECK(w.alpha == 1.0);
    CHECK(w.beta == 0.0);
    const SmoothingWeights p = smoothing_weights("linear", k, 1e-310, 12);
    CHECK(p.alpha == 1.0 / 12);
    CHECK(p.beta == doctest::Approx(1.0 / 12));
  }
  // Up to k = 2 t the schedule is the formula as it was: 1 - (11/12) 1.5 = -0.375, at the floor.
  CHECK(smoothing_weights("linear", 150, 100, 12).alpha == 1.0 / 12);
  CHECK(smoothing_weights("linear", 50, 100, 12).alpha == 1.0 - (1.0 - 1.0 / 12) * 0.5);
}

TEST_CASE("alpha_min: the schedules stop at max(1/m, alpha_min)") {
  // m = 4, floor 0.997: beta = 0.001 per peer once the decay is over.
  CHECK(smoothing_weights("linear", 0, 100, 4, 0.997).alpha == 1.0);
  CHECK(smoothing_weights("linear", 50, 100, 4, 0.997).alpha == doctest::Approx(0.9985));
  const SmoothingWeights late = smoothing_weights("linear", 100000, 100, 4, 0.997);
  CHECK(late.alpha == doctest::Approx(0.997));
  CHECK(late.beta == doctest::Approx(0.001));
  CHECK(smoothing_weights("constant", 1, 100, 4, 0.997).alpha == doctest::Approx(0.997));
  // A floor below 1/m changes nothing: 1/m still bounds alpha from below.
  CHECK(smoothing_weights("linear", 5000, 100, 4, 0.1).alpha == doctest::Approx(0.25));
  CHECK(smoothing_weights("linear", 30, 100, 4, 0.1).alpha ==
        smoothing_weights("linear", 30, 100, 4).alpha);
  // With fewer agents in a round (ComA), m = 2: the floor still holds, beta = 1 - alpha.
  const SmoothingWeights two = smoothing_weights("linear", 100000, 100, 2, 0.997);
  CHECK(two.alpha == doctest::Approx(0.997));
  CHECK(two.beta == doctest::Approx(0.003));
}

TEST_CASE("smoothing average: the formula, order independence, alpha = 1 independence") {
  Rng rng(11);
  const int m = 5;
  std::vector<Params> x(m, Params(7));
  for (auto& v : x)
    for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = rng.normal();
  std::vector<std::pair<int, const Params*>> in;
  for (int i = 0; i < m; ++i) in.emplace_back(10 + i, &x[i]);
  const SmoothingWeights w = smoothing_weights("linear", 30, 100, m);
  const auto out = smoothing_average(in, w);
  REQUIRE(out.size() == static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    CHECK(out[i].first == 10 + i);
    Params expect = w.alpha * x[i];
    for (int j = 0; j < m; ++j)
      if (j != i) expect += w.beta * x[j];
    CHECK((out[i].second - expect).cwiseAbs().maxCoeff() < 1e-12);
  }
  // Any input order gives bit-identical outputs.
  auto shuffled = in;
  std::reverse(shuffled.begin(), shuffled.end());
  std::swap(shuffled[1], shuffled[3]);
  const auto out2 = smoothing_average(shuffled, w);
  for (int i = 0; i < m; ++i) {
    CHECK(out2[i].first == out[i].first);
    CHECK(out2[i].second == out[i].second);
  }
  // alpha = 1: every agent keeps exactly its own parameters.
  SmoothingWeights local{1.0, 0.0, m};
  const auto same = smoothing_average(in, local);
  for (int i = 0; i < m; ++i) CHECK(same[i].second == x[i]);
  // alpha = 1/m: everyone gets the mean.
  const auto avg = smoothing_average(in, smoothing_weights("constant", 1, 100, m));
  for (int i = 1; i < m; ++i) CHECK((avg[i].second - avg[0].second).cwiseAbs().maxCoeff() < 1e-12);
}
