// MlpPolicy: the initialisation contract, sampling statistics, greedy actions, the REINFORCE
// learner's use, determinism across threads and non-finite logits.
#include <doctest/doctest.h>

#include <thread>

#include "agents/mlp_util.hpp"

using namespace fedrl;
using namespace fedrl::mlptest;

TEST_CASE("mlp: initialisation U(-1/sqrt(fan_in), 1/sqrt(fan_in)) from the seed's stream") {
  // fan_in differs from fan_out in every layer, so a bound from the wrong one shows.
  MlpConfig c = discrete(10, {50, 30}, MlpActivation::kRelu, true, 3);
  c.init_seed = 42;
  MlpPolicy p(c);
  const int fan_in[] = {10, 50, 30}, fan_out[] = {50, 30, 3};
  for (int l = 0; l < 3; ++l) {
    CAPTURE(l);
    const double bound = 1.0 / std::sqrt(fan_in[l]);
    const Eigen::Index nw = static_cast<Eigen::Index>(fan_in[l]) * fan_out[l];
    for (const auto& [off, count] : {std::pair{p.weight_offset(l), nw},
                                     std::pair{p.bias_offset(l), Eigen::Index{fan_out[l]}}}) {
      const auto seg = p.params().segment(off, count);
      CHECK(seg.cwiseAbs().maxCoeff() <= bound);
      if (count >= 30) {  // spread over the interval, centred
        CHECK(seg.maxCoeff() > 0.8 * bound);
        CHECK(seg.minCoeff() < -0.8 * bound);
        CHECK(std::abs(seg.mean()) < 0.3 * bound);
      }
    }
  }
  // The exact contract: the flat order, one uniform(-bound, bound) draw each.
  Rng rng = Rng::stream(42, 0, "mlp_init");
  Params want(p.num_params());
  for (int l = 0; l < 3; ++l) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in[l]));
    for (Eigen::Index i = p.weight_offset(l); i < p.bias_offset(l) + fan_out[l]; ++i)
      want[i] = rng.uniform(-bound, bound);
  }
  CHECK(p.params() == want);

  MlpPolicy same(c);
  CHECK(same.params() == p.params());
  c.init_seed = 43;
  MlpPolicy other(c);
  CHECK((other.params() - p.params()).cwiseAbs().minCoeff() > 0);
  // initialize() restores the seed's parameters.
  p.params().setConstant(3.0);
  p.initialize();
  CHECK(p.params() == same.params());

  MlpConfig gc = gaussian(3, {8}, MlpActivation::kRelu, false, 2);
  gc.log_std_init = -0.7;
  MlpPolicy g(gc);
  CHECK(g.params()[g.log_std_offset()] == -0.7);
  CHECK(g.params()[g.log_std_offset() + 1] == -0.7);
  gc.log_std_init = 0.0;  // the default
  CHECK(MlpPolicy(gc).params().tail(2) == Eigen::Vector2d::Zero());
}

TEST_CASE("mlp: categorical sampling follows the probabilities; greedy draws nothing") {
  MlpPolicy p(discrete(4, {8}, MlpActivation::kTanh, false, 3));
  randomize(p, 31, 0.5);
  Rng orng(32);
  const Observation o = random_obs(4, orng);
  Eigen::VectorXd pr;
  p.probabilities(o, pr);
  REQUIRE(pr.minCoeff() > 0.05);
  const int n = 200000;
  std::vector<int> count(3, 0);
  Rng rng(33), twin(33);
  for (int k = 0; k < n; ++k) {
    const int a = p.sample_action(o, rng, false);
    ++count[static_cast<std::size_t>(a)];
    // The same draw as run_episode's rng.categorical(probabilities).
    if (k < 100) CHECK(a == static_cast<int>(twin.categorical(pr.data(), 3)));
  }
  for (int b = 0; b < 3; ++b) {
    const double sd = std::sqrt(pr[b] * (1 - pr[b]) / n);
    CHECK(std::abs(count[static_cast<std::size_t>(b)] / double(n) - pr[b]) < 5 * sd);
  }
  Rng before = rng;
  const int g = p.sample_action(o, rng, true);
  CHECK(g == static_cast<int>(std::max_element(pr.data(), pr.data() + 3) - pr.data()));
  CHECK(g == p.greedy_action(o));
  CHECK(rng.next_u64() == before.next_u64());  // no draw
}

TEST_CASE("mlp: greedy ties go to the lowest action") {
  MlpPolicy p(discrete(2, {}, MlpActivation::kRelu, false, 4));
  p.params().setZero();  // every logit 0
  Observation o;
  o.features = {0.3f, -0.2f};
  CHECK(p.greedy_action(o) == 0);
  p.params()[p.bias_offset(0) + 2] = 1.0;
  p.params()[p.bias_offset(0) + 3] = 1.0;
  CHECK(p.greedy_action(o) == 2);
  p.params()[p.bias_offset(0) + 1] = 1.0;
  CHECK(p.greedy_action(o) == 1);
}

TEST_CASE("mlp: Gaussian sampling has mean mu and std exp(log_std); greedy is the mean") {
  MlpConfig c = gaussian(4, {6, 5}, MlpActivation::kTanh, true, 2);
  MlpPolicy p(c);
  randomize(p, 41, 0.8);
  p.params()[p.log_std_offset()] = -0.3;
  p.params()[p.log_std_offset() + 1] = 0.4;
  Rng orng(42);
  const Observation o = random_obs(4, orng);
  double mu[2];
  p.mean_action(o, mu);
  const double sd[2] = {std::exp(-0.3), std::exp(0.4)};
  const int n = 200000;
  double sum[2] = {0, 0}, sq[2] = {0, 0}, cross = 0;
  Rng rng(43), twin(43);
  for (int k = 0; k < n; ++k) {
    double a[2];
    p.sample_continuous(o, rng, false, a);
    if (k < 10)  // mean + std * normal(), component by component
      for (int d = 0; d < 2; ++d) CHECK(a[d] == mu[d] + sd[d] * twin.normal());
    for (int d = 0; d < 2; ++d) {
      sum[d] += a[d] - mu[d];
      sq[d] += (a[d] - mu[d]) * (a[d] - mu[d]);
    }
    cross += (a[0] - mu[0]) * (a[1] - mu[1]);
  }
  for (int d = 0; d < 2; ++d) {
    CHECK(std::abs(sum[d] / n) < 5 * sd[d] / std::sqrt(n));
    const double s = std::sqrt(sq[d] / n);
    CHECK(std::abs(s - sd[d]) < 5 * sd[d] / std::sqrt(2.0 * n));
  }
  CHECK(std::abs(cross / n / (sd[0] * sd[1])) < 5 / std::sqrt(n));  // independent components
  Rng before = rng;
  double a[2];
  p.sample_continuous(o, rng, true, a);
  CHECK(a[0] == mu[0]);
  CHECK(a[1] == mu[1]);
  CHECK(rng.next_u64() == before.next_u64());  // no draw
}

TEST_CASE("mlp: the REINFORCE learner's use (weights, accumulation, recorded probabilities)") {
  MlpPolicy p(MlpConfig{});
  randomize(p, 51, 0.8);
  Rng rng(52);
  const Observation o = random_obs(4, rng);
  // Weight w gives w times the weight-1 gradient, entropy term included.
  for (double w : {2.5, -0.75, 0.0}) {
    const Params g1 = gradient(p, o, 1, 1.0, 0.0);
    CHECK((gradient(p, o, 1, w, 0.0) - w * g1).cwiseAbs().maxCoeff() <=
          1e-15 * g1.cwiseAbs().maxCoeff());
    const Params h = gradient(p, o, 1, 0.0, 1.0);
    CHECK((gradient(p, o, 1, w, 0.4) - (w * g1 + 0.4 * h)).cwiseAbs().maxCoeff() <=
          1e-15 * (g1.cwiseAbs().maxCoeff() + h.cwiseAbs().maxCoeff()));
  }
  // An episode as Learner::gradient sees it: returns as weights, one call per step, with or
  // without the probabilities recorded while acting (the same bits).
  std::vector<Observation> obs;
  std::vector<int> actions;
  std::vector<double> probs, returns;
  double acc = 0;
  for (int t = 0; t < 30; ++t) {
    obs.push_back(random_obs(4, rng));
    Eigen::VectorXd pr;
    p.probabilities(obs.back(), pr);
    probs.insert(probs.end(), pr.data(), pr.data() + pr.size());
    actions.push_back(p.sample_action(obs.back(), rng, false));
    returns.push_back(rng.uniform(0.0, 10.0));
  }
  Params a = Params::Zero(p.num_params()), b = a;
  for (int t = 0; t < 30; ++t) {
    p.accumulate_gradient(obs[t], actions[t], returns[t], 0.01, a);
    p.accumulate_gradient_from(probs.data() + 2 * t, obs[t], actions[t], returns[t], 0.01, b);
  }
  CHECK(a == b);
  // A small step along it raises sum_t G_t log pi(a_t|s_t).
  auto objective = [&] {
    double j = 0;
    for (int t = 0; t < 30; ++t) j += returns[t] * p.log_prob(obs[t], actions[t]);
    return j;
  };
  a.setZero();
  for (int t = 0; t < 30; ++t) p.accumulate_gradient(obs[t], actions[t], returns[t], 0.0, a);
  acc = objective();
  p.params() += 1e-4 * a;
  CHECK(objective() > acc);
}

TEST_CASE("mlp: deterministic, clone-independent and safe to read from several threads") {
  MlpPolicy p(MlpConfig{});
  randomize(p, 61, 0.8);
  const Steps s = random_steps(p, 200, 62);
  auto run = [&](const MlpPolicy& q, Params& g, std::vector<double>& pr) {
    g = Params::Zero(q.num_params());
    pr.clear();
    Eigen::VectorXd v;
    for (int r = 0; r < 200; ++r) {
      q.probabilities(s.obs[r], v);
      pr.push_back(v[0]);
      q.accumulate_gradient(s.obs[r], s.actions[r], s.weights[r], 0.1, g);
    }
    q.accumulate_batch_gradient(s.rows.data(), s.actions.data(), s.weights.data(), 200, 0.1, g);
  };
  Params g0, g1, g2;
  std::vector<double> p0, p1, p2;
  run(p, g0, p0);
  std::unique_ptr<Policy> c = p.clone();
  CHECK(c->params() == p.params());
  run(dynamic_cast<const MlpPolicy&>(*c), g1, p1);
  CHECK(g1 == g0);
  CHECK(p1 == p0);
  c->params()[0] += 1.0;  // the clone owns its parameters
  CHECK(c->params()[0] != p.params()[0]);
  std::thread t1([&] { run(p, g1, p1); });
  std::thread t2([&] { run(p, g2, p2); });
  t1.join();
  t2.join();
  CHECK(g1 == g0);
  CHECK(g2 == g0);
  CHECK(p1 == p0);
  CHECK(p2 == p0);
}

TEST_CASE("mlp: non-finite logits follow softmax()'s rules") {
  MlpPolicy p(discrete(2, {}, MlpActivation::kRelu, false, 3));
  p.params().setZero();
  Observation o;
  o.features = {1.0f, 2.0f};
  p.params()[p.bias_offset(0) + 1] = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd pr;
  p.probabilities(o, pr);
  CHECK(pr == Eigen::Vector3d::Constant(1.0 / 3));
  CHECK(p.log_prob(o, 2) == std::log(1.0 / 3));
  p.params()[p.bias_offset(0) + 1] = std::numeric_limits<double>::infinity();
  p.probabilities(o, pr);
  CHECK(pr == Eigen::Vector3d(0, 1, 0));
  CHECK(p.log_prob(o, 0) == -std::numeric_limits<double>::infinity());
  CHECK(p.greedy_action(o) == 1);
}
