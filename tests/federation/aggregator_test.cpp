// Each aggregation rule on the small case worked by hand in its header comment (STYLE lesson 16),
// ties, the c > 2f requirement, and the server's reply formula around a rule.
#include "federation/aggregators/aggregator.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <map>

#include "test_util.hpp"

using namespace fedrl;

namespace {
using test::v2;

// Inputs from (agent, vector) pairs; the vectors live in `store`.
AggInputs inputs(std::vector<Params>& store, const std::vector<int>& agents) {
  AggInputs in;
  for (std::size_t j = 0; j < store.size(); ++j) in.push_back(AggInput{agents[j], &store[j]});
  return in;
}
AggInputs inputs(std::vector<Params>& store) {
  std::vector<int> ids(store.size());
  for (std::size_t j = 0; j < ids.size(); ++j) ids[j] = static_cast<int>(j);
  return inputs(store, ids);
}

std::unique_ptr<Aggregator> rule(const std::string& name, int f = 1, int q = 0, double tau = 0.0,
                                 const std::string& scope = "others") {
  AggregatorConfig c;
  c.name = name;
  c.f = f;
  c.params.set("defense.q", std::int64_t{q});
  c.params.set("defense.tau", tau);
  c.scope = scope;
  auto a = make_aggregator(c);
  REQUIRE(a);
  return a;
}

void check_near(const Params& got, const Params& want, double tol = 0.0) {
  REQUIRE(got.size() == want.size());
  for (Eigen::Index i = 0; i < got.size(); ++i) {
    INFO("coordinate " << i << ": " << got[i] << " vs " << want[i]);
    if (tol == 0.0)
      CHECK(got[i] == want[i]);
    else
      CHECK(std::abs(got[i] - want[i]) <= tol);
  }
}
}  // namespace

TEST_CASE("mean: the paper's replies, scope others and all (aggregator_mean.cpp's example)") {
  // alpha = 0.5, m = 3, beta = 0.25. Others: theta_0^+ = 0.25 ((3, 6) + (6, 0)) = (2.25, 1.5);
  // theta_1^+ = 0.5 (3, 6) + 0.25 (6, 0) = (3, 3); theta_2^+ = (3, 0) + 0.25 (3, 6) = (3.75, 1.5).
  std::vector<Params> x = {v2(0, 0), v2(3, 6), v2(6, 0)};
  const SmoothingWeights w{0.5, 0.25, 3};
  const auto out = rule("mean")->replies(inputs(x), w, {0, 1, 2});
  REQUIRE(out.size() == 3);
  check_near(out[0].theta, v2(2.25, 1.5));
  check_near(out[1].theta, v2(3, 3));
  check_near(out[2].theta, v2(3.75, 1.5));
  for (const Reply& r : out) CHECK_FALSE(r.fallback);
  // The async form: the same values.
  check_near(rule("mean")->reply(inputs(x), w, 1).theta, v2(3, 3));
  // Scope all: R = (9/3, 6/3) = (3, 2); theta_0^+ = 0.5 (0, 0) + 0.5 (3, 2) = (1.5, 1).
  check_near(rule("mean", 1, 0, 0.0, "all")->replies(inputs(x), w, {0}).front().theta, v2(1.5, 1));
}

TEST_CASE("median: odd and even c") {
  // Coordinates {0, 1, 10} -> 1 and {0, 3, -2} -> 0.
  std::vector<Params> x = {v2(0, 0), v2(1, 3), v2(10, -2)};
  check_near(rule("median")->aggregate(inputs(x)), v2(1, 0));
  // Adding (4, 1): sorted 0 1 4 10 -> (1 + 4)/2 = 2.5; -2 0 1 3 -> (0 + 1)/2 = 0.5.
  x.push_back(v2(4, 1));
  check_near(rule("median")->aggregate(inputs(x)), v2(2.5, 0.5));
  // A NaN input (a poisoned update) sorts above every number instead of breaking the sort:
  // {0, 1, NaN} -> 1.
  std::vector<Params> y = {v2(0, 0), v2(1, 1), v2(std::nan(""), 5)};
  check_near(rule("median")->aggregate(inputs(y)), v2(1, 1));
}

TEST_CASE("trimmed_mean: drops the f largest and f smallest per coordinate") {
  // f = 1. Coordinate 0 sorted 0 1 2 4 10, kept 1 2 4: 7/3. Coordinate 1 sorted -2 0 1 3 5,
  // kept 0 1 3: 4/3.
  std::vector<Params> x = {v2(0, 0), v2(1, 3), v2(10, -2), v2(2, 1), v2(4, 5)};
  check_near(rule("trimmed_mean")->aggregate(inputs(x)), v2(7.0 / 3, 4.0 / 3));
  // f = 2 keeps only the middle value: the median (2, 1).
  check_near(rule("trimmed_mean", 2)->aggregate(inputs(x)), v2(2, 1));
  // Tied values: {5, 5, 5, 0, 9} drops one 0 and the 9: (5 + 5 + 5)/3 = 5.
  std::vector<Params> t = {v2(5, 0), v2(5, 0), v2(5, 0), v2(0, 0), v2(9, 0)};
  check_near(rule("trimmed_mean")->aggregate(inputs(t)), v2(5, 0));
}

TEST_CASE("krum: the input of least score; ties to the lowest agent id") {
  // f = 1, c = 5, 2 neighbours. Squared distances: 01 4, 02 9, 03 4, 04 200, 12 1, 13 8, 14 164,
  // 23 13, 24 149, 34 164. Scores: x0 4 + 4 = 8, x1 1 + 4 = 5, x2 1 + 9 = 10, x3 4 + 8 = 12,
  // x4 149 + 164 = 313.
  std::vector<Params> x = {v2(0, 0), v2(2, 0), v2(3, 0), v2(0, 2), v2(10, 10)};
  const auto scores = krum_scores(inputs(x), 2);
  CHECK(scores == std::vector<double>{8, 5, 10, 12, 313});
  check_near(rule("krum")->aggregate(inputs(x)), v2(2, 0));
  // A tie, given out of agent order: agents 7 (0, 0), 3 (1, 0), 5 (9, 0), f = 0, 1 neighbour.
  // Squared distances: 7-3 1, 7-5 81, 3-5 64. Scores 7: 1, 3: 1, 5: 64: agents 3 and 7 tie,
  // agent 3 wins: R = (1, 0).
  std::vector<Params> t = {v2(0, 0), v2(1, 0), v2(9, 0)};
  check_near(rule("krum", 0)->aggregate(sorted_by_agent(inputs(t, {7, 3, 5}))), v2(1, 0));
  // The same through replies() (scope all sorts the inputs itself).
  check_near(rule("krum", 0, 0, 0.0, "all")
                 ->replies(inputs(t, {7, 3, 5}), SmoothingWeights{0.0, 0.5, 3}, {5})
                 .front()
                 .theta,
             v2(1, 0));
}

TEST_CASE("krum: the neighbour count c - f - 2 decides the winner, in both code paths") {
  // f = 1, c = 5: 2 neighbours. x0 (1, 2), x1 (3, 0), x2 (5, 0), x3 (5, 1), x4 (4, 1). Squared
  // distances: 01 8, 02 20, 03 17, 04 10, 12 4, 13 5, 14 2, 23 1, 24 2, 34 1. Nearest first:
  // x0 8 10 17, x1 2 4 5, x2 1 2 4, x3 1 1 5, x4 1 2 2. With 2 neighbours the scores are 18, 6,
  // 3, 2, 3: R = x3 = (5, 1). One neighbour fewer (scores 8, 2, 1, 1, 1) would pick x2 (a tie
  // to the lowest id), one more (35, 11, 7, 7, 5) x4: the count is what picks x3.
  std::vector<Params> x = {v2(1, 2), v2(3, 0), v2(5, 0), v2(5, 1), v2(4, 1)};
  CHECK(krum_scores(inputs(x), 2) == std::vector<double>{18, 6, 3, 2, 3});
  CHECK(krum_scores(inputs(x), 1) == std::vector<double>{8, 2, 1, 1, 1});
  CHECK(krum_scores(inputs(x), 3) == std::vector<double>{35, 11, 7, 7, 5});
  check_near(rule("krum")->aggregate(inputs(x)), v2(5, 1));
  // The leave-one-out path (scope others): a sixth input far away, left out, leaves the same five
  // (c = 5 per reply): R = x3 again; leaving out x3 instead, c = 5 of x0, x1, x2, x4, x5: x2 and x4
  // are each other's nearest (2) and next x1 (4, 2): scores x2 6, x4 4: R = x4.
  std::vector<Params> y = x;
  y.push_back(v2(100, 100));
  const auto without = rule("krum")->aggregate_without(inputs(y), {5, 3});
  REQUIRE(without.size() == 2);
  check_near(without[0], v2(5, 1));
  check_near(without[1], v2(4, 1));
}

TEST_CASE("multi_krum: the mean of the q inputs of least score") {
  // Krum's example: scores x0 8, x1 5, x2 10, x3 12, x4 313. q = c - f = 4: x0, x1, x2, x3:
  // ((0 + 2 + 3 + 0)/4, (0 + 0 + 0 + 2)/4) = (1.25, 0.5). q = 2: x1 and x0: (1, 0). q = 1: krum.
  std::vector<Params> x = {v2(0, 0), v2(2, 0), v2(3, 0), v2(0, 2), v2(10, 10)};
  check_near(rule("multi_krum")->aggregate(inputs(x)), v2(1.25, 0.5));
  check_near(rule("multi_krum", 1, 2)->aggregate(inputs(x)), v2(1, 0));
  check_near(rule("multi_krum", 1, 1)->aggregate(inputs(x)), v2(2, 0));
  // q larger than c - f uses c - f.
  check_near(rule("multi_krum", 1, 9)->aggregate(inputs(x)), v2(1.25, 0.5));
  // A tie at the cut: agents 7 (0, 0), 3 (1, 0), 5 (9, 0), f = 0, q = 1: agents 3 and 7 tie at
  // score 1, agent 3 is taken: (1, 0).
  std::vector<Params> t = {v2(0, 0), v2(1, 0), v2(9, 0)};
  check_near(rule("multi_krum", 0, 1)->aggregate(sorted_by_agent(inputs(t, {7, 3, 5}))), v2(1, 0));
}

TEST_CASE("geometric_median: where a convex quadrilateral's diagonals cross") {
  // Diagonal x0-x2: (4t, 2t); x1-x3: (4 - 4s, 6s); they meet at s = 1/4, t = 3/4: (3, 1.5). The
  // start (the coordinate-wise median) is (2, 1).
  std::vector<Params> x = {v2(0, 0), v2(4, 0), v2(4, 2), v2(0, 6)};
  check_near(coordinate_median(inputs(x)), v2(2, 1));
  check_near(rule("geometric_median")->aggregate(inputs(x)), v2(3, 1.5), 1e-6);
  // Collinear, odd c: the middle point (1, 1) (the start; it stays there within 1e-8).
  std::vector<Params> y = {v2(0, 0), v2(1, 1), v2(5, 5)};
  check_near(rule("geometric_median")->aggregate(inputs(y)), v2(1, 1), 1e-7);
  // One step only stops short of (3, 1.5).
  AggregatorConfig c;
  c.name = "geometric_median";
  c.params.set("defense.gm_iterations", std::int64_t{1});
  CHECK((make_aggregator(c)->aggregate(inputs(x)) - v2(3, 1.5)).norm() > 1e-3);
}

TEST_CASE("geometric_median: the stopping rule is relative, the same at every scale") {
  // The quadrilateral above from v_0 = (2, 1): its distances are sqrt(5) to x0, x1, x2 and
  // sqrt(29) to x3, so v_1 = ((8 / sqrt 5) / w, (2 / sqrt 5 + 6 / sqrt 29) / w) with
  // w = 3 / sqrt 5 + 1 / sqrt 29: (2.34245..., 1.31510...), a step of 0.46536 from v_0, whose
  // norm is sqrt 5 = 2.23607. With defense.gm_tolerance = 0.5 the rule stops there (0.46536 <=
  // 0.5 x 2.23607), and the same for the inputs scaled by s: R = s v_1 for every s. (A tolerance
  // read as absolute would stop at s = 1e-3 and 1 but go on at 1e3 and 1e6.)
  const double r5 = std::sqrt(5.0), r29 = std::sqrt(29.0), w = 3 / r5 + 1 / r29;
  const Params v1 = v2((8 / r5) / w, (2 / r5 + 6 / r29) / w);
  for (double scale : {1e-3, 1.0, 1e3, 1e6}) {
    INFO("scale " << scale);
    std::vector<Params> x = {v2(0, 0), v2(4 * scale, 0), v2(4 * scale, 2 * scale),
                             v2(0, 6 * scale)};
    AggregatorConfig c;
    c.name = "geometric_median";
    c.params.set("defense.gm_tolerance", 0.5);
    check_near(make_aggregator(c)->aggregate(inputs(x)), scale * v1, 1e-12 * scale);
    // A tolerance of 0.2 (0.447 x scale) takes a second step, at every scale alike.
    c.params.set("defense.gm_tolerance", 0.2);
    CHECK((make_aggregator(c)->aggregate(inputs(x)) - scale * v1).norm() > 1e-3 * scale);
  }
}

TEST_CASE("centered_clipping: L clipped steps from the coordinate-wise median") {
  // tau = 1, L = 3. v = (0.5, 7). Step 1: differences -0.5, -0.5, 0.5, 9.5 -> clipped 1: sum 0.5,
  // v = 0.625. Step 2: -0.625, -0.625, 0.375, 1: sum 0.125, v = 0.65625. Step 3: -0.65625,
  // -0.65625, 0.34375, 1: sum 0.03125, v = 0.6640625.
  std::vector<Params> x = {v2(0, 7), v2(0, 7), v2(1, 7), v2(10, 7)};
  check_near(rule("centered_clipping", 1, 0, 1.0)->aggregate(inputs(x)), v2(0.6640625, 7), 1e-12);
  // Default tau: the distances 0.5, 0.5, 0.5, 9.5 have median 0.5; each step sums to 0.
  check_near(rule("centered_clipping")->aggregate(inputs(x)), v2(0.5, 7), 1e-12);
}

TEST_CASE("norm_clipping: scaled to the median norm, then averaged") {
  // Norms 5, 1, 10: M = 5, (6, 8) becomes (3, 4): R = ((3 + 0 + 3)/3, (4 + 1 + 4)/3) = (2, 3).
  std::vector<Params> x = {v2(3, 4), v2(0, 1), v2(6, 8)};
  check_near(rule("norm_clipping")->aggregate(inputs(x)), v2(2, 3), 1e-15);
}

TEST_CASE("replies: R_i over the others, or one R over all, mixed with alpha") {
  // median, f = 1, alpha = 0.25. x0 = (0, 0), x1 = (1, 3), x2 = (10, -2), x3 = (4, 1).
  // Scope others: R_0 = median of x1, x2, x3 = (4, 1): theta_0^+ = 0.75 (4, 1) = (3, 0.75).
  // R_2 = median of x0, x1, x3 = (1, 1): theta_2^+ = 0.25 (10, -2) + 0.75 (1, 1) = (3.25, 0.25).
  // Scope all: R = (2.5, 0.5) for everyone: theta_0^+ = (1.875, 0.375).
  std::vector<Params> x = {v2(0, 0), v2(1, 3), v2(10, -2), v2(4, 1)};
  const SmoothingWeights w{0.25, 0.25, 4};
  const auto out = rule("median")->replies(inputs(x), w, {2, 0});
  REQUIRE(out.size() == 2);
  CHECK(out[0].agent == 2);
  check_near(out[0].theta, v2(3.25, 0.25));
  check_near(out[1].theta, v2(3, 0.75));
  CHECK(out[1].weights.alpha == 0.25);
  check_near(rule("median", 1, 0, 0.0, "all")->replies(inputs(x), w, {0}).front().theta,
             v2(1.875, 0.375));
}

TEST_CASE("too few inputs: the agent's own parameters, counted as a fallback") {
  // trimmed_mean, f = 1 needs c >= 3; m = 3 under scope others gives c = 2.
  std::vector<Params> x = {v2(0, 0), v2(1, 3), v2(10, -2)};
  const auto out = rule("trimmed_mean")->replies(inputs(x), SmoothingWeights{0.5, 0.25, 3}, {1});
  REQUIRE(out.size() == 1);
  CHECK(out[0].fallback);
  check_near(out[0].theta, v2(1, 3));
  CHECK(out[0].weights.alpha == 1.0);
  CHECK(out[0].weights.beta == 0.0);
  CHECK(out[0].weights.m == 1);
  // Scope all gives c = 3: enough.
  AggregatorConfig c;
  c.name = "trimmed_mean";
  c.scope = "all";
  CHECK_FALSE(
      make_aggregator(c)->replies(inputs(x), SmoothingWeights{0.5, 0.25, 3}, {1})[0].fallback);
  // m = 1: nothing to aggregate, own parameters, not a fallback.
  std::vector<Params> one = {v2(2, 2)};
  const auto alone = rule("krum")->replies(inputs(one), SmoothingWeights{1.0, 0.0, 1}, {0});
  CHECK_FALSE(alone[0].fallback);
  check_near(alone[0].theta, v2(2, 2));
}

TEST_CASE("every rule's minimum number of inputs (c > 2f; krum and multi_krum c > 2f + 2)") {
  const std::map<std::string, std::vector<int>> need = {
      // f = 0, 1, 2
      {"mean", {1, 1, 1}},
      {"median", {1, 3, 5}},
      {"trimmed_mean", {1, 3, 5}},
      {"krum", {3, 5, 7}},
      {"multi_krum", {3, 5, 7}},
      {"geometric_median", {1, 3, 5}},
      {"centered_clipping", {1, 3, 5}},
      {"norm_clipping", {1, 3, 5}},
  };
  CHECK(need.size() == aggregator_names().size());
  for (const auto& [name, by_f] : need)
    for (int f = 0; f < 3; ++f) {
      INFO(name << ", f = " << f);
      CHECK(rule(name, f)->min_inputs() == by_f[f]);
    }
}
