// The gradient strategies by hand (SPEC 12): FedPG-BR's filter on worked sets of gradients (who
// passes at T, the fallback to 2 sigma, nobody), the SCSG direction with hand-computed importance
// weights, N_t's law, every gradient attack's output on a worked gradient, and fedpg's round with
// the mean of K agents against a lone agent with K times the batch.
#include <doctest/doctest.h>

#include <cmath>
#include <map>

#include "agents/learner.hpp"
#include "agents/policy.hpp"
#include "engine/rng.hpp"
#include "experiments/runner.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "federation/attacks/attack.hpp"
#include "federation/server_policy.hpp"
#include "federation/strategies/fedpg_br.hpp"
#include "federation/strategies/strategy.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
using test::v2;

AggInputs inputs(const std::vector<Params>& gs) {
  AggInputs xs;
  for (std::size_t i = 0; i < gs.size(); ++i) xs.push_back(AggInput{static_cast<int>(i), &gs[i]});
  return xs;
}

using test::step;
}  // namespace

TEST_CASE("fedpg_br filter: who passes at T, the fallback to 2 sigma, and nobody") {
  // K = 3, B_t = 1, sigma = 0.5, delta = 0.6: V = 2 ln 10 = 4.605, T = 2 * 0.5 * sqrt(4.605) =
  // 2.146. (0, 0), (1, 0), (9, 0): within T of agent 0 are 0, 1 (2 > 3/2), of agent 1 the same, of
  // agent 2 only itself: S = {0, 1}, mean (0.5, 0), centre agent 0 (a tie with 1: the lowest id),
  // G = {0, 1}; |G| = 2 >= (1 - 0.4) 3.
  FedpgBrFilter f{0.5, 0.6, 0.4};
  const std::vector<Params> a = {v2(0, 0), v2(1, 0), v2(9, 0)};
  CHECK(fedpg_br_filter(inputs(a), 1, f) == std::vector<int>{0, 1});
  // Agent 2 at distance 2.1 from agent 1 (2.1 < T, but 3.1 from agent 0): within T of agent 0:
  // {0, 1}; of 1: {0, 1, 2}; of 2: {1, 2}: S = all, mean (1.367, 0), centre agent 1, G = all.
  const std::vector<Params> b = {v2(0, 0), v2(1, 0), v2(3.1, 0)};
  CHECK(fedpg_br_filter(inputs(b), 1, f) == std::vector<int>{0, 1, 2});
  // "More than K/2", not "at least": K = 4 at 0, 1, 10, 11 (T = 2 * 0.5 sqrt(2 ln(8/0.6)) =
  // 2.276, 2 sigma = 1): everyone sees 2 of 4 at either radius: S empty, G empty.
  const std::vector<Params> pairs = {v2(0, 0), v2(1, 0), v2(10, 0), v2(11, 0)};
  CHECK(fedpg_br_filter(inputs(pairs), 1, f).empty());
  // The fallback: B_t = 20, sigma = 1: T = 2 sqrt(4.605 / 20) = 0.960 < 2 sigma = 2. (0, 0),
  // (1.5, 0), (3, 0): at T everyone is alone (S empty); at 2: agent 0 sees {0, 1}, 1 sees all, 2
  // sees {1, 2}: S = all, mean (1.5, 0) = agent 1, G = within 2 of agent 1 = all.
  FedpgBrFilter g{1.0, 0.6, 0.4};
  const std::vector<Params> c = {v2(0, 0), v2(1.5, 0), v2(3, 0)};
  CHECK(fedpg_br_filter(inputs(c), 20, g) == std::vector<int>{0, 1, 2});
  // With 2 sigma = 1.4 (sigma 0.7; T = 0.672): still everyone alone: G empty, no step.
  FedpgBrFilter h{0.7, 0.6, 0.4};
  CHECK(fedpg_br_filter(inputs(c), 20, h).empty());
  // |G| < (1 - alpha) K also falls back: K = 5, B_t = 20, sigma = 1 (T = 2 sqrt(2 ln(50/3) / 20)
  // = 1.061). Agents 0, 1, 2 at 0, 1, 2 and 3, 4 far at 50, 51: at T, 0 sees {0, 1}, 1 sees
  // {0, 1, 2}, 2 sees {1, 2}, 3 and 4 see each other: only agent 1 has more than 5/2: S = {1},
  // G = {0, 1, 2}: 3 >= 3, kept.
  const std::vector<Params> d = {v2(0, 0), v2(1, 0), v2(2, 0), v2(50, 0), v2(51, 0)};
  CHECK(fedpg_br_filter(inputs(d), 20, g) == std::vector<int>{0, 1, 2});
  // The fallback's wider radius changes who passes: sigma 1.3, agents at 0, 1, 2, 3.5, 51.
  const std::vector<Params> e = {v2(0, 0), v2(1, 0), v2(2, 0), v2(3.5, 0), v2(51, 0)};
  // At T = 2.6 sqrt(5.627 / 20) = 1.379: 0 sees {0, 1}; 1 sees {0, 1, 2}; 2 sees {1, 2}; 3 sees
  // {3}: S = {1}, G = {0, 1, 2}: with alpha 0.1, 3 < 4.5: the fallback. At 2 sigma = 2.6: 0 sees
  // {0, 1, 2}, 1 sees {0, 1, 2, 3}, 2 sees {0, 1, 2, 3}, 3 sees {1, 2, 3}: S = {0, 1, 2, 3},
  // mean 1.625, centre agent 2 (0.375 < 0.625), G = within 2.6 of 2: {0, 1, 2, 3}.
  FedpgBrFilter wide{1.3, 0.6, 0.1};
  CHECK(fedpg_br_filter(inputs(e), 20, wide) == std::vector<int>{0, 1, 2, 3});
  FedpgBrFilter narrow{1.3, 0.6, 0.4};  // needs 3: kept at T
  CHECK(fedpg_br_filter(inputs(e), 20, narrow) == std::vector<int>{0, 1, 2});
}

TEST_CASE("fedpg_br SCSG: the direction with hand-computed importance weights") {
  // One state, two actions. theta_0 = (0, 0): pi_0 = (1/2, 1/2); theta_n = (ln 3, 0): pi_n =
  // (3/4, 1/4). gamma = 1, episodes averaged, no normalisation.
  LearnerConfig c;
  c.gamma = 1.0;
  Learner est(c);
  TabularSoftmaxPolicy p0(1, 2), pn(1, 2);
  pn.params() = v2(std::log(3.0), 0.0);
  const Params mu = v2(0.25, -1.0);
  // tau_1 = (a 0, r 1): w = (1/2) / (3/4) = 2/3; g_n = (1/4, -1/4), g_0 = (1/2, -1/2):
  // g_n - w g_0 = (-1/12, 1/12). tau_2 = (a 1, r 2): w = (1/2) / (1/4) = 2; g_n = 2 (-3/4, 3/4),
  // g_0 = 2 (-1/2, 1/2): (1/2, -1/2). v = their mean + mu = (5/24, -5/24) + mu.
  Params v;
  scsg_direction(est, pn, p0, {{step(0, 0, 1.0)}, {step(0, 1, 2.0)}}, mu, v);
  CHECK(v[0] == doctest::Approx(5.0 / 24 + 0.25).epsilon(1e-14));
  CHECK(v[1] == doctest::Approx(-5.0 / 24 - 1.0).epsilon(1e-14));
  // A two-step trajectory (a 0, r 1), (a 1, r 0): w = (2/3)(2) = 4/3; returns-to-go 1, 0:
  // g_n = (1/4, -1/4), g_0 = (1/2, -1/2): g_n - (4/3) g_0 = (-5/12, 5/12).
  CHECK(trajectory_log_prob(p0, {step(0, 0, 1.0), step(0, 1, 0.0)}) -
            trajectory_log_prob(pn, {step(0, 0, 1.0), step(0, 1, 0.0)}) ==
        doctest::Approx(std::log(4.0 / 3.0)).epsilon(1e-14));
  scsg_direction(est, pn, p0, {{step(0, 0, 1.0), step(0, 1, 0.0)}}, mu, v);
  CHECK(v[0] == doctest::Approx(-5.0 / 12 + 0.25).epsilon(1e-14));
  CHECK(v[1] == doctest::Approx(5.0 / 12 - 1.0).epsilon(1e-14));
  // At theta_n = theta_0 every weight is 1 and the two gradients cancel: v = mu.
  scsg_direction(est, p0, p0, {{step(0, 0, 1.0), step(0, 1, 3.0)}, {step(0, 1, 2.0)}}, mu, v);
  CHECK(v[0] == doctest::Approx(0.25).epsilon(1e-15));
  CHECK(v[1] == doctest::Approx(-1.0).epsilon(1e-15));
}

TEST_CASE("fedpg_br: N_t ~ Geometric(p) on 1, 2, ..., mean 1/p") {
  Rng rng(9);
  std::map<int, int> count;
  const int n = 100000;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const int k = geometric_steps(rng, 0.2);
    ++count[k];
    sum += k;
  }
  // Mean 1/p = 5 (sd sqrt(1 - p)/p = 4.47; 4 standard errors: 0.057); P(1) = 0.2, P(2) = 0.16.
  CHECK(count.begin()->first == 1);
  CHECK(std::abs(sum / n - 5.0) < 0.057);
  CHECK(count[1] / double(n) == doctest::Approx(0.2).epsilon(0.03));
  CHECK(count[2] / double(n) == doctest::Approx(0.16).epsilon(0.04));
  Rng sure(1);
  CHECK(geometric_steps(sure, 1.0) == 1);
}

TEST_CASE("gradient attacks: each one's output on a worked gradient") {
  // Under a gradient strategy an adversary's input is its own gradient g, the initial point 0
  // and no exchange (Federation::attack_input).
  const Params zero = Params::Zero(4);
  Params g(4);
  g << 1.0, 3.0, 10.0, 10.5;
  const SmoothingWeights w{};
  auto share = [&](AttackConfig c, Rng& r, const std::vector<Eigen::Index>* tensors = nullptr) {
    c.n_agents = 10;
    AttackInput in{zero, g, false, zero, zero, w, r, nullptr, true, tensors};
    return make_attack(c)->share(in);
  };
  Rng r(3);
  AttackConfig sf;
  sf.name = "sign_flip";
  sf.lambda = 2.5;
  Params want(4);
  want << -2.5, -7.5, -25.0, -26.25;
  CHECK(share(sf, r) == want);  // -lambda g
  AttackConfig zg;
  zg.name = "zero_gradient";
  CHECK(share(zg, r) == zero);
  // range_noise: tensors [0, 2) and [2, 4), ranges 2 and 0.5: each coordinate + u * 6 and u * 1.5,
  // u ~ U(-1, 1) from the adversary's stream in coordinate order.
  AttackConfig rn;
  rn.name = "range_noise";
  const std::vector<Eigen::Index> tensors = {0, 2};
  Rng a(11), same(11);
  const Params out = share(rn, a, &tensors);
  const double scale[] = {6.0, 6.0, 1.5, 1.5};
  for (int i = 0; i < 4; ++i) {
    const double u = same.uniform(-1.0, 1.0);
    CHECK(out[i] == doctest::Approx(g[i] + u * scale[i]).epsilon(1e-15));
    CHECK(std::abs(out[i] - g[i]) <= scale[i]);
  }
  // Without tensor starts: one tensor, range 9.5: scale 28.5.
  Rng b(11), again(11);
  const Params one = share(rn, b);
  for (int i = 0; i < 4; ++i)
    CHECK(one[i] == doctest::Approx(g[i] + again.uniform(-1.0, 1.0) * 28.5).epsilon(1e-15));
  // The honest-gradient attacks send their own estimate of their (rewritten) experience.
  for (const char* name : {"random_action", "fixed_action", "random_reward"}) {
    AttackConfig c;
    c.name = name;
    CHECK(share(c, r) == g);
  }
}

TEST_CASE("fixed_action always acts 0; random_reward shuffles the rewards within an episode") {
  AttackConfig c;
  c.name = "fixed_action";
  auto atk = make_attack(c);
  // Its actor on a discrete task: probability 1 on action 0 whatever the observation.
  class TwoActions final : public Environment {
   public:
    std::string name() const override { return "two"; }
    int num_actions() const override { return 2; }
    int num_states() const override { return 1; }
    void reset(Rng&) override {}
    const Observation& observation() const override { return obs_; }
    StepResult step(int, Rng&) override { return {}; }
    void set_objective(Objective) override {}
    std::unique_ptr<Environment> clone() const override {
      return std::make_unique<TwoActions>(*this);
    }

   private:
    Observation obs_;
  };
  TwoActions env;
  const Policy* actor = atk->actor(env);
  REQUIRE(actor != nullptr);
  Eigen::VectorXd p;
  actor->probabilities(Observation{}, p);
  CHECK(p.size() == 2);
  CHECK(p[0] == 1.0);
  CHECK(p[1] == 0.0);
  // random_reward: (1, 2, 3) in one of the 6 orders, each about 1/6 of 60000 draws; the states and
  // actions stay.
  AttackConfig rr;
  rr.name = "random_reward";
  auto shuffler = make_attack(rr);
  Rng rng(4);
  std::map<std::vector<double>, int> orders;
  bool kept = true;
  for (int i = 0; i < 60000; ++i) {
    Trajectory t = {step(0, 1, 1.0), step(1, 0, 2.0), step(2, 1, 3.0)};
    shuffler->rewrite(t, rng);
    kept = kept && t[0].obs.index == 0 && t[2].obs.index == 2 && t[1].action == 0;
    ++orders[{t[0].reward, t[1].reward, t[2].reward}];
  }
  CHECK(kept);
  CHECK(orders.size() == 6);
  for (const auto& [order, n] : orders)
    CHECK(n / 60000.0 == doctest::Approx(1.0 / 6).epsilon(0.05));
}

TEST_CASE("fedpg: the mean of K agents' gradients is a lone agent's with K times the batch") {
  // K = 4 agents with B = 3 episodes each from one pool of 12 random episodes (tabular, 3
  // states, 2 actions, theta random): GPOMDP averages over episodes, so the mean of the K
  // estimates is the estimate over all 12, and the server's Adam step is the same.
  TabularSoftmaxPolicy pol(3, 2);
  Rng rng(21);
  for (Eigen::Index i = 0; i < pol.num_params(); ++i) pol.params()[i] = rng.uniform(-1, 1);
  std::vector<Trajectory> pool(12);
  for (Trajectory& t : pool) {
    const int len = 1 + static_cast<int>(rng.uniform_int(5));
    for (int s = 0; s < len; ++s)
      t.push_back(step(static_cast<int>(rng.uniform_int(3)), static_cast<int>(rng.uniform_int(2)),
                       rng.uniform(-1, 2)));
  }
  LearnerConfig lc;
  lc.gamma = 0.99;
  lc.normalize_returns = true;
  Learner est(lc);
  std::vector<Params> gs(4);
  for (int k = 0; k < 4; ++k)
    est.batch_gradient(pol, {pool.begin() + 3 * k, pool.begin() + 3 * k + 3}, gs[k]);
  Params lone;
  est.batch_gradient(pol, pool, lone);

  StrategyConfig sc;
  sc.name = "fedpg";
  auto strategy = make_strategy(sc);
  AggregatorConfig ac;
  ac.scope = "all";
  auto mean = make_aggregator(ac);
  auto server = [&] {
    LearnerConfig step = lc;
    step.optimizer = Optimizer::kAdam;
    step.learning_rate = strategy->server_lr();
    auto s = std::make_unique<ServerPolicy>(step, lc);
    s->policy = pol.clone();
    s->aggregator = mean.get();
    return s;
  };
  const AggInputs xs = inputs(gs);
  CHECK((mean->aggregate(xs) - lone).cwiseAbs().maxCoeff() < 1e-15);
  auto fed = server(), one = server();
  for (int round = 0; round < 3; ++round) {  // three steps, Adam's moments carried
    CHECK(strategy->step(*fed, xs, round).stepped);
    CHECK(strategy->step(*one, AggInputs{AggInput{0, &lone}}, round).stepped);
  }
  CHECK(fed->version == 3);
  CHECK((fed->policy->params() - one->policy->params()).cwiseAbs().maxCoeff() < 1e-15);
  CHECK(fed->policy->params() != pol.params());
  // One agent's batch of 3 is another estimate: the test could tell them apart.
  CHECK((gs[0] - lone).cwiseAbs().maxCoeff() > 1e-3);
}

TEST_CASE("fedpg_br keeps three sign-flippers out where fedpg's mean follows them") {
  // FedPG-BR's CartPole setting, K = 10, agents 0-2 send -2.5 g, 30 rounds, seeds 1-4: the mean
  // walks theta down the gradient (greedy returns about 9, the pole falls at once); fedpg_br's
  // filter excludes all three by the end and its theta learns (greedy 105-425 by round 30).
  const char* toml =
      "[run]\nepisodes = 30\neval_episodes = 10\neval_greedy = true\n"
      "[federation]\nn_agents = 10\nstrategy = \"fedpg_br\"\n"
      "[env]\nkind = \"cartpole\"\n"
      "[learner]\ngamma = 0.999\nbatch = 16\nnormalize_returns = true\naverage = \"steps\"\n"
      "[adversary]\nagents = [0, 1, 2]\nattack = [\"sign_flip\"]\nlambda = [2.5]\n";
  for (int seed = 1; seed <= 4; ++seed) {
    CAPTURE(seed);
    const std::string s = "run.seed=" + std::to_string(seed);
    const RunResult br = run_once(test::scenario_from(toml, {s}));
    const RunResult mean = run_once(test::scenario_from(toml, {s, "federation.strategy=fedpg"}));
    CHECK(mean.eval_return < 20.0);
    CHECK(br.eval_return > 90.0);
    REQUIRE(br.detection_adversaries.size() == 3);
    for (const AdversaryDetection& a : br.detection_adversaries) CHECK(a.detected_round);
    CHECK(*br.false_alarm_rate < 0.15);
  }
}

TEST_CASE("under fedpg an adversary's attack acts on its own gradient estimate") {
  // `noise` with sigma 1e-12 adds almost nothing to what it is given: if that is the adversary's
  // gradient, the run is the honest run to within rounding (the same episodes; the server's
  // theta within 1e-6: Adam divides by tiny moments); were it its parameters, three of ten agents
  // would send theta.
  const char* toml =
      "[run]\nepisodes = 10\neval_episodes = 5\neval_greedy = true\n"
      "[federation]\nn_agents = 10\nstrategy = \"fedpg\"\n"
      "[env]\nkind = \"cartpole\"\n"
      "[learner]\nbatch = 4\nnormalize_returns = true\n";
  const RunResult honest = run_once(test::scenario_from(toml));
  const RunResult noisy = run_once(test::scenario_from(
      toml, {"adversary.agents=[0, 1, 2]", "adversary.attack=noise", "adversary.sigma=1e-12"}));
  REQUIRE(honest.episodes.size() == noisy.episodes.size());
  for (std::size_t i = 0; i < honest.episodes.size(); ++i)
    CHECK(honest.episodes[i].steps == noisy.episodes[i].steps);
  CHECK(noisy.consensus_norm == doctest::Approx(honest.consensus_norm).epsilon(1e-6));
  CHECK(noisy.fingerprint != honest.fingerprint);
}

TEST_CASE("gradient strategies' curves count trajectories per agent by the clock under async") {
  // 4 agents, agent 3 ten times slower, async fedpg, 20 rounds of B = 2, a point every 5 of the
  // server's rounds (its 20th, 40th, ... gradient, whoever sent them: the fast agents have sent
  // about 6 each and the straggler 1 at the first), counting every trajectory sampled by then over
  // the 4 agents: at least k rounds x B (the 20 gradients' 40 trajectories / 4), plus batches
  // sampled and not yet received; 2 x 20 = 40 when every agent is done.
  const char* toml =
      "[run]\nepisodes = 20\neval_episodes = 1\ncurve_every = 5\ncurve_episodes = 1\n"
      "[federation]\nn_agents = 4\nstrategy = \"fedpg\"\nrounds = \"async\"\n"
      "[env]\nkind = \"cartpole\"\n"
      "[learner]\nbatch = 2\n"
      "[timing]\nstep_time = [0.001, 0.001, 0.001, 0.01]\n";
  const RunResult r = run_once(test::scenario_from(toml));
  REQUIRE(r.curve.size() == 4);
  double last = 0.0;
  for (const CurvePoint& c : r.curve) {
    CHECK(c.agent == -1);
    CHECK(c.trajectories >= last);
    last = c.trajectories;
    // Every trajectory sampled by then, over 4 agents: exactly what the episode records say.
    double total = 0.0;
    for (const EpisodeRecord& e : r.episodes)
      if (e.sim_time <= c.time) total += e.trajectories;
    CHECK(c.trajectories == doctest::Approx(total / 4).epsilon(1e-15));
    CHECK(c.trajectories >= 2.0 * c.round);
    // The server's round k comes at its 4k-th gradient, before the straggler's k-th.
    long straggler = 0;
    for (const EpisodeRecord& e : r.episodes)
      if (e.agent == 3 && e.sim_time <= c.time) ++straggler;
    if (c.round < 20) CHECK(straggler < c.round);
  }
  CHECK(r.curve.front().round == 5);
  CHECK(r.curve.back().round == 20);
  CHECK(r.curve.back().trajectories == 40.0);
}

TEST_CASE("fedpg_br's filter decides about every gradient: the adversaries' share flagged") {
  // Sync, 10 agents, agents 0-2 sign-flipping, 12 rounds: one decision per agent and round.
  const char* toml =
      "[run]\nepisodes = 12\neval_episodes = 1\n"
      "[federation]\nn_agents = 10\nstrategy = \"fedpg_br\"\n"
      "[env]\nkind = \"cartpole\"\n"
      "[learner]\ngamma = 0.999\nbatch = 16\nnormalize_returns = true\naverage = \"steps\"\n"
      "[adversary]\nagents = [0, 1, 2]\nattack = [\"sign_flip\"]\nlambda = [2.5]\n";
  const RunResult r = run_once(test::scenario_from(toml));
  CHECK(r.decisions == 120);
  REQUIRE(r.detection_adversaries.size() == 3);
  for (const AdversaryDetection& a : r.detection_adversaries) {
    CHECK(a.decisions_attacking == 12);
    CHECK(a.decisions_attacking_flagged > 6);  // -2.5 g lies far from the honest gradients
  }
}
