// The detectors from the literature (SPEC 13): each on the example worked by hand in its header
// comment (foolsgold.cpp, dnc.cpp, fldetector.cpp, history_cusum.cpp).
#include <doctest/doctest.h>

#include <cmath>
#include <deque>

#include "federation/detectors/detector.hpp"

using namespace fedrl;

namespace {
DetectorConfig config(const std::string& name, int n) {
  DetectorConfig c;
  c.name = name;
  c.n_agents = n;
  return c;
}

// Updates of two parameters each, agents 0..n-1.
struct Updates2 {
  std::vector<Params> x;
  AggInputs in;
  explicit Updates2(std::vector<std::pair<double, double>> v) {
    for (const auto& [a, b] : v) {
      Params p(2);
      p << a, b;
      x.push_back(p);
    }
    for (std::size_t i = 0; i < x.size(); ++i) in.push_back(AggInput{static_cast<int>(i), &x[i]});
  }
};
struct Updates1 {
  std::vector<Params> x;
  AggInputs in;
  explicit Updates1(std::vector<double> v) {
    for (double d : v) x.push_back(Params::Constant(1, d));
    for (std::size_t i = 0; i < x.size(); ++i) in.push_back(AggInput{static_cast<int>(i), &x[i]});
  }
};
std::vector<int> all(int n) {
  std::vector<int> v;
  for (int i = 0; i < n; ++i) v.push_back(i);
  return v;
}
}  // namespace

TEST_CASE("foolsgold: the header's worked example (colluders, history, pardoning)") {
  DetectorConfig c = config("foolsgold", 5);
  c.params.set("defense.foolsgold_kappa", 0.5);
  c.params.set("defense.foolsgold_h", 0.4);
  const auto det = make_detector(c);
  REQUIRE(det);
  CHECK(det->uses_updates());
  const Updates2 v1({{1, 0}, {0, 1}, {0, 0}, {-1, -1}, {-1, -1}});  // median (0, 0)
  CHECK(det->see_updates(v1.in, all(5)) == all(5));
  // Weights 1, 1, 1 (the logit of 0.99, ln 99 + 0.5 = 5.09, clipped), 0, 0: 1 - w = 0, 0, 0, 1, 1.
  const std::vector<double> s1 = {0, 0, 0, 0.5, 0.5};
  for (int j = 0; j < 5; ++j) CHECK(det->statistic(j) == s1[j]);
  CHECK(det->flagged(3));
  CHECK(det->flagged(4));
  CHECK_FALSE(det->flagged(0));
  // View 2: agent 3 alone moves, to (2, 0); the median stays (0, 0). Histories (1, 0), (0, 1),
  // (0, 0), (1, -1), (-1, -1): agents 0 and 3 now alike (cos 0.7071), 3 and 4 orthogonal. Their
  // weight 1 - 0.7071 = 0.2929 has the logit ln(0.2929 / 0.7071) + 0.5 = -0.381: 0.
  const Updates2 v2({{0, 0}, {0, 0}, {0, 0}, {2, 0}, {0, 0}});
  det->see_updates(v2.in, all(5));
  const std::vector<double> s2 = {0.5, 0, 0, 1.0, 0};
  for (int j = 0; j < 5; ++j) CHECK(det->statistic(j) == s2[j]);
  CHECK(det->flagged(0));
  CHECK(det->flagged(3));
  CHECK_FALSE(det->flagged(1));
  CHECK_FALSE(det->flagged(2));
  CHECK_FALSE(det->flagged(4));  // cleared
}

TEST_CASE("foolsgold: pardoning spares an agent only partly like a pair of sybils") {
  // Seven agents, three parameters, median (0, 0, 0): agents 0 and 1 send (1, 0, 0), agent 2
  // (0.6, 0.8, 0), agent 3 (0, 0, 1), agents 4-6 nothing. cs_01 = 1, cs_02 = cs_12 = 0.6, the rest
  // 0; v = 1, 1, 0.6, 0, 0, 0, 0. Pardoning: cs_20 = cs_21 = 0.6 x 0.6 / 1 = 0.36, so w_2 = 0.64
  // (without it 0.4); w = 0, 0, 0.64, 1, 1, 1, 1 -> 0.64 keeps its logit ln(0.64 / 0.36) + 0.5 =
  // 1.08 -> 1 (without pardoning ln(0.4 / 0.6) + 0.5 = 0.09): 1 - w = 1, 1, 0, 0, 0, 0, 0.
  DetectorConfig c = config("foolsgold", 7);
  c.params.set("defense.foolsgold_kappa", 0.0);
  c.params.set("defense.foolsgold_h", 100.0);
  const auto det = make_detector(c);
  std::vector<Params> x(7, Params::Zero(3));
  x[0] << 1, 0, 0;
  x[1] << 1, 0, 0;
  x[2] << 0.6, 0.8, 0;
  x[3] << 0, 0, 1;
  AggInputs in;
  for (int i = 0; i < 7; ++i) in.push_back(AggInput{i, &x[static_cast<std::size_t>(i)]});
  det->see_updates(in, all(7));
  CHECK(det->statistic(0) == 1.0);
  CHECK(det->statistic(1) == 1.0);
  CHECK(det->statistic(2) == 0.0);
  for (int j = 3; j < 7; ++j) CHECK(det->statistic(j) == 0.0);
}

TEST_CASE("foolsgold: a lone outlier is not a sybil; only fresh agents add to their history") {
  DetectorConfig c = config("foolsgold", 4);
  c.params.set("defense.foolsgold_kappa", 0.0);
  c.params.set("defense.foolsgold_h", 0.0);
  const auto det = make_detector(c);
  // Agent 3 far from the rest but like no one: every weight 1, every S 0.
  const Updates2 v({{1, 0}, {0, 1}, {-1, 0}, {0, -10}});
  det->see_updates(v.in, all(4));
  for (int j = 0; j < 4; ++j) {
    CHECK(det->statistic(j) == 0.0);
    CHECK_FALSE(det->flagged(j));
  }
  // Only agent 0 fresh: only its history grows, and only it is decided.
  CHECK(det->see_updates(v.in, {0}) == std::vector<int>{0});
}

TEST_CASE("dnc: the header's worked example") {
  DetectorConfig c = config("dnc", 5);
  c.params.set("defense.dnc_iterations", std::int64_t{1});
  c.params.set("defense.dnc_f", std::int64_t{1});
  c.params.set("defense.dnc_c", 1.0);
  c.params.set("defense.dnc_kappa", 3.0);
  c.params.set("defense.dnc_h", 10.0);
  const auto det = make_detector(c);
  REQUIRE(det);
  const Updates2 v({{0, 1}, {0, -1}, {1, 0}, {-1, 0}, {6, 0}});
  CHECK(det->see_updates(v.in, all(5)) == all(5));
  // Scores 1.44, 1.44, 0.04, 4.84, 23.04; agent 4 removed, 23.04 / 1.44 = 16, minus kappa 3.
  CHECK(det->statistic(4) == doctest::Approx(13.0).epsilon(1e-12));
  CHECK(det->flagged(4));
  for (int j = 0; j < 4; ++j) {
    CHECK(det->statistic(j) == 0.0);
    CHECK_FALSE(det->flagged(j));
  }
  // With f = 2 agent 3 (score 4.84, the second highest) is removed too: 4.84 / 1.44 = 3.36,
  // S_3 = 0.36, not flagged.
  c.params.set("defense.dnc_f", std::int64_t{2});
  const auto two = make_detector(c);
  two->see_updates(v.in, all(5));
  CHECK(two->statistic(3) == doctest::Approx(4.84 / 1.44 - 3.0).epsilon(1e-12));
  CHECK_FALSE(two->flagged(3));
  CHECK(two->statistic(2) == 0.0);
}

TEST_CASE("dnc: random coordinate subsets come from the run seed's stream") {
  DetectorConfig c = config("dnc", 5);
  c.params.set("defense.dnc_dims", std::int64_t{1});  // one of two coordinates per iteration
  c.params.set("defense.dnc_iterations", std::int64_t{8});
  c.params.set("defense.dnc_f", std::int64_t{1});
  c.params.set("defense.dnc_kappa", 0.0);
  c.params.set("defense.dnc_h", 1e9);
  // Agent 4 stands out on the first coordinate only, agent 3 on the second only.
  const Updates2 v({{0, 0}, {1, 1}, {-1, -1}, {0, 9}, {9, 0}});
  auto run = [&](std::uint64_t seed) {
    c.seed = seed;
    const auto det = make_detector(c);
    det->see_updates(v.in, all(5));
    return std::pair{det->statistic(3), det->statistic(4)};
  };
  const auto a = run(7), b = run(7);
  CHECK(a == b);  // the same seed draws the same subsets
  // Each iteration removes whichever of 3 and 4 its coordinate shows: over 8 draws both are
  // removed at least once for these seeds, and their scores depend on how often each was drawn.
  CHECK(a.first > 0.0);
  CHECK(a.second > 0.0);
  bool differs = false;
  for (std::uint64_t s = 1; s <= 5 && !differs; ++s) differs = run(s) != a;
  CHECK(differs);
}

TEST_CASE("fldetector: the L-BFGS product and the two-cluster split of its header") {
  // One pair s = 2, y = 1: B v = (y / s) v.
  const std::deque<Params> s{Params::Constant(1, 2.0)}, y{Params::Constant(1, 1.0)};
  CHECK(lbfgs_hessian_product(s, y, Params::Constant(1, 3.0))[0] ==
        doctest::Approx(1.5).epsilon(1e-12));
  // No pair, or a zero step: no curvature.
  CHECK(lbfgs_hessian_product({}, {}, Params::Constant(1, 3.0))[0] == 0.0);
  CHECK(lbfgs_hessian_product({Params::Constant(1, 0.0)}, y, Params::Constant(1, 3.0))[0] == 0.0);
  // Two pairs on a quadratic with Hessian diag(2, 4): s1 = (1, 0), y1 = (2, 0); s2 = (0, 1),
  // y2 = (0, 4): the compact form recovers B = diag(2, 4) exactly (sigma = 4; A = diag(2, 4), L =
  // 0):
  // [[4 S^T S, L], [L^T, -D]] = [[4, 0, 0, 0], [0, 4, 0, 0], [0, 0, -2, 0], [0, 0, 0, -4]],
  // rhs = (4 v1, 4 v2, 2 v1, 4 v2), p = (v1, v2, -v1, -v2),
  // B v = 4 v - 4 (v1, v2) - (2 (-v1), 4 (-v2)) = (2 v1, 4 v2).
  Params s1(2), y1(2), s2(2), y2(2), v(2);
  s1 << 1, 0;
  y1 << 2, 0;
  s2 << 0, 1;
  y2 << 0, 4;
  v << 1, 1;
  const Params bv = lbfgs_hessian_product({s1, s2}, {y1, y2}, v);
  CHECK(bv[0] == doctest::Approx(2.0).epsilon(1e-12));
  CHECK(bv[1] == doctest::Approx(4.0).epsilon(1e-12));
  CHECK(two_means_split({0.8, 1.0, 1.2, 5.0}) == 3);
  CHECK(two_means_split({0.0, 0.0, 10.0, 10.0}) == 2);
  CHECK(two_means_split({1.0, 2.0}) == 1);
}

TEST_CASE("fldetector: an agent whose updates cannot be predicted is flagged, by hand") {
  DetectorConfig c = config("fldetector", 4);
  c.params.set("defense.fld_window", std::int64_t{1});
  c.params.set("defense.fld_ratio", 2.0);
  c.params.set("defense.fld_kappa", 0.5);
  c.params.set("defense.fld_h", 0.4);
  const auto det = make_detector(c);
  REQUIRE(det);
  // One parameter. View 1 only sets the global model.
  const Updates1 v1({0, 1, 1, 2});  // M_1 = 1
  CHECK(det->see_updates(v1.in, all(4)).empty());
  // View 2: w = M_1 = 1, g = theta - 1 = -1, 0, 0, 1 (first updates: nothing to predict yet).
  const Updates1 v2({0, 1, 1, 2});  // M_2 = 1
  CHECK(det->see_updates(v2.in, all(4)).empty());
  // View 3: w = M_2 = 1, no pair yet (the pair needs two global steps): B = 0, prediction = the
  // last update. g = -1, 0.5, 0, 11 (agent 3 jumps), errors |g - g_prev| = 0, 0.5, 0, 10, median
  // 0.25, normalised 0, 2, 0, 40; window 1: suspicions 0, 2, 0, 40; sorted 0, 0, 2, 40. Splits:
  // {0} | {0, 2, 40}: SS 1016; {0, 0} | {2, 40}: 722; {0, 0, 2} | {40}: 2.67, the least. The high
  // cluster {agent 3} is a minority and 40 >= 2 x 0.667: x_3 = 1, S_3 = 1 - 0.5 > 0.4, flagged.
  const Updates1 v3({0, 1.5, 1, 12});
  CHECK(det->see_updates(v3.in, all(4)) == all(4));
  CHECK(det->statistic(3) == 0.5);
  CHECK(det->flagged(3));
  for (int j = 0; j < 3; ++j) {
    CHECK(det->statistic(j) == 0.0);
    CHECK_FALSE(det->flagged(j));
  }
}

TEST_CASE("history_cusum: the header's worked example") {
  DetectorConfig c = config("history_cusum", 4);
  c.params.set("defense.history_window", std::int64_t{2});
  c.params.set("defense.history_kappa", 2.0);
  c.params.set("defense.history_h", 3.0);
  const auto det = make_detector(c);
  REQUIRE(det);
  const Updates1 v1({0, 1, 2, 10}), v2({0, 1, 2, 1}), v3({0, 1, 2, 41});
  CHECK(det->see_updates(v1.in, all(4)).empty());  // filling the baselines
  CHECK(det->see_updates(v2.in, all(4)).empty());
  CHECK(det->see_updates(v3.in, all(4)) == all(4));
  // Baselines 1.75, 0.25, 1.25, 4.25; scores 1.5, 0.5, 0.5, 39.5.
  CHECK(det->statistic(0) == 0.0);
  CHECK(det->statistic(1) == 0.0);  // 0.5 / 0.25 = 2 = kappa
  CHECK(det->statistic(2) == 0.0);
  CHECK(det->statistic(3) == doctest::Approx(39.5 / 4.25 - 2.0).epsilon(1e-12));
  CHECK(det->flagged(3));
  // A flagged score does not enter the baseline: the same view again adds 39.5 / 4.25 - 2 more.
  det->see_updates(v3.in, all(4));
  CHECK(det->statistic(3) == doctest::Approx(2 * (39.5 / 4.25 - 2.0)).epsilon(1e-12));
  // Agent 1's baseline took its 0.5: median(0, 0.5) = 0.25 still; agent 0's (2, 1.5) = 1.75.
  CHECK(det->statistic(0) == 0.0);
}
