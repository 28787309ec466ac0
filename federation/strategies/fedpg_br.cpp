// `fedpg_br` (FedPG-BR, Fan et al., NeurIPS 2021, Alg. 1; SPEC 12), a gradient strategy: the server
// holds one policy theta_0; each round:
//  (1) it draws the batch size B_t ~ U{fedpg_br.batch_min .. batch_max} and broadcasts theta_0;
//      each of the K agents samples B_t episodes and sends mu_k, its mean GPOMDP gradient;
//  (2) the filter (Alg. 1.1): T = 2 sigma sqrt(V / B_t), V = 2 ln(2K / delta);
//      S = the agents for which more than K/2 of the K gradients (their own included) lie within T;
//      centre = the member of S closest to the mean of S (ties: the lowest id);
//      G = the agents within T of the centre. If S or G is empty or |G| < (1 - alpha) K, both
//      steps again with the radius 2 sigma (not scaled by sqrt(V / B_t)). mu = the mean over G;
//      no step if G is still empty. Whoever is not in G is excluded (a flag decision, SPEC 11);
//  (3) SCSG at the server, in its own environment on its own device time: N_t ~ Geometric(p =
//      b / (B_t + b)) (support 1, 2, ...); step n samples b episodes with theta_n and moves
//      theta_{n+1} = Adam(theta_n, v), v = (1/b) sum_j [g(tau_j | theta_n) - w_j g(tau_j |
//      theta_0)] + mu, w_j = prod_t pi_theta_0(a_t | s_t) / pi_theta_n(a_t | s_t); theta_t =
//      theta_N. (At n = 0, theta_n = theta_0 and every w_j = 1: v = mu.)
// Distances are Euclidean. K is the number of gradients the round holds (all agents under sync).
// Example (filter, K = 3, B_t = 1, sigma = 0.5, delta = 0.6): V = 2 ln 10 = 4.605, T = 2.146.
// Gradients (0, 0), (1, 0), (9, 0): within T of (0, 0) are agents 0, 1 (2 > 1.5); of (1, 0) also
// 0, 1; of (9, 0) only 2: S = {0, 1}, mean (0.5, 0), centre agent 0 (distance 0.5, tie with 1:
// the lowest id), G = {0, 1} (|G| = 2 >= 0.6 * 3): mu = (0.5, 0), agent 2 excluded.
#include "federation/strategies/fedpg_br.hpp"

#include <cmath>

#include "agents/episode.hpp"
#include "federation/strategies/strategy.hpp"

namespace fedrl {

double trajectory_log_prob(const Policy& policy, const Trajectory& traj) {
  double total = 0.0;
  Eigen::VectorXd p;
  for (const Transition& t : traj) {
    if (policy.action_dim() > 0) {
      total += policy.log_prob_continuous(t.obs, t.value.data());
    } else {
      policy.probabilities(t.obs, p);
      total += std::log(p[t.action]);
    }
  }
  return total;
}

namespace {
// S, its centre and G at radius r (d: the pairwise distances).
std::vector<int> select(const AggInputs& xs, const Eigen::MatrixXd& d, double r) {
  const int k = static_cast<int>(xs.size());
  std::vector<int> s;
  for (int i = 0; i < k; ++i) {
    int close = 0;
    for (int j = 0; j < k; ++j) close += d(i, j) <= r ? 1 : 0;
    if (2 * close > k) s.push_back(i);
  }
  if (s.empty()) return {};
  Params mean = Params::Zero(xs.front().theta->size());
  for (int i : s) mean += *xs[static_cast<std::size_t>(i)].theta;
  mean /= static_cast<double>(s.size());
  int centre = s.front();
  double best = (*xs[static_cast<std::size_t>(centre)].theta - mean).norm();
  for (int i : s) {
    const double e = (*xs[static_cast<std::size_t>(i)].theta - mean).norm();
    if (e < best) best = e, centre = i;
  }
  std::vector<int> g;
  for (int i = 0; i < k; ++i)
    if (d(i, centre) <= r) g.push_back(i);
  return g;
}
}  // namespace

std::vector<int> fedpg_br_filter(const AggInputs& xs, int batch, const FedpgBrFilter& f) {
  const int k = static_cast<int>(xs.size());
  if (k == 0) return {};
  Eigen::MatrixXd d(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) d(i, j) = (*xs[i].theta - *xs[j].theta).norm();
  const double v = 2.0 * std::log(2.0 * k / f.delta);
  const double t = 2.0 * f.sigma * std::sqrt(v / batch);
  std::vector<int> g = select(xs, d, t);
  if (g.empty() || static_cast<double>(g.size()) < (1.0 - f.alpha) * k)
    g = select(xs, d, 2.0 * f.sigma);
  return g;
}

void scsg_direction(const Learner& estimator, const Policy& theta_n, const Policy& theta_0,
                    const std::vector<Trajectory>& batch, const Params& mu, Params& v) {
  std::vector<double> w(batch.size());
  for (std::size_t j = 0; j < batch.size(); ++j)
    w[j] =
        std::exp(trajectory_log_prob(theta_0, batch[j]) - trajectory_log_prob(theta_n, batch[j]));
  Params g0;
  estimator.batch_gradient(theta_n, batch, v);
  estimator.weighted_batch_gradient(theta_0, batch, &w, g0);
  v -= g0;
  v += mu;
}

int geometric_steps(Rng& rng, double p) {
  int steps = 1;
  while (rng.uniform() >= p) ++steps;
  return steps;
}

namespace {
class FedpgBrStrategy final : public GradientStrategy {
 public:
  explicit FedpgBrStrategy(const StrategyConfig& cfg)
      : GradientStrategy(cfg),
        batch_min_(static_cast<int>(cfg.params.get_int("fedpg_br.batch_min"))),
        batch_max_(static_cast<int>(cfg.params.get_int("fedpg_br.batch_max"))),
        b_(static_cast<int>(cfg.params.get_int("fedpg_br.b"))),
        filter_{cfg.params.get_double("fedpg_br.sigma"), cfg.params.get_double("fedpg_br.delta"),
                cfg.params.get_double("fedpg_br.alpha")} {
    if (batch_min_ > batch_max_)
      cfg.params.fail("fedpg_br.batch_max",
                      "at least fedpg_br.batch_min = " + std::to_string(batch_min_),
                      std::to_string(batch_max_));
  }
  bool flags_agents() const override { return true; }
  int next_batch(ServerPolicy& server, int) const override {
    return batch_min_ + static_cast<int>(server.rng.uniform_int(
                            static_cast<std::uint64_t>(batch_max_ - batch_min_ + 1)));
  }

  ServerStep step(ServerPolicy& server, const AggInputs& gradients, long) const override {
    ServerStep out;
    out.filtered = true;
    const AggInputs xs = sorted_by_agent(gradients);
    std::vector<int> good = fedpg_br_filter(xs, server.batch, filter_);
    std::vector<char> in(xs.size(), 0);
    for (int g : good) in[static_cast<std::size_t>(g)] = 1;
    for (std::size_t t = 0; t < xs.size(); ++t)
      if (!in[t]) out.excluded.push_back(xs[t].agent);
    if (good.empty()) return out;
    Params mu = Params::Zero(xs.front().theta->size());
    for (int g : good) mu += *xs[static_cast<std::size_t>(g)].theta;
    mu /= static_cast<double>(good.size());
    scsg(server, mu, out);
    return out;
  }

 private:
  // The inner loop, from theta_0 = the server's theta.
  void scsg(ServerPolicy& server, const Params& mu, ServerStep& out) const {
    const int steps = geometric_steps(server.rng, static_cast<double>(b_) / (server.batch + b_));
    server.anchor->params() = server.policy->params();
    Params v;
    std::vector<Trajectory> trajs(static_cast<std::size_t>(b_));
    long env_steps = 0;
    for (int n = 0; n < steps; ++n) {
      for (Trajectory& traj : trajs) {
        traj.clear();
        env_steps +=
            run_episode(*server.env, *server.policy, server.rng, false, server.max_steps, &traj)
                .steps;
      }
      scsg_direction(server.estimator, *server.policy, *server.anchor, trajs, mu, v);
      server.optimizer.apply(server.policy->params(), v);
      ++server.version;
    }
    out.stepped = true;
    out.server_trajectories = static_cast<long>(steps) * b_;
    out.compute_time = mul_time(server.step_time, env_steps);
  }

  int batch_min_, batch_max_, b_;
  FedpgBrFilter filter_;
};
}  // namespace

ParamSpecs fedpg_params();  // fedpg.cpp: fedpg.lr, shared

ParamSpecs fedpg_br_params() {
  using T = ParamType;
  ParamSpecs v = fedpg_params();
  ParamSpecs own = {
      make_spec("fedpg_br.batch_min", T::kInt, std::int64_t{12}, "episodes",
                "fedpg_br: the batch size B_t is drawn uniformly in [batch_min, batch_max] "
                "each round",
                1.0),
      make_spec("fedpg_br.batch_max", T::kInt, std::int64_t{20}, "episodes",
                "fedpg_br: the largest B_t", 1.0),
      make_spec("fedpg_br.b", T::kInt, std::int64_t{4}, "episodes",
                "fedpg_br: episodes per step of the server's SCSG inner loop (its mini-batch)",
                1.0),
      make_spec("fedpg_br.sigma", T::kDouble, 0.06, "",
                "fedpg_br: the filter's variance bound sigma (radii 2 sigma sqrt(V / B_t), "
                "then 2 sigma)",
                0.0, std::nullopt, {}, true),
      make_spec("fedpg_br.delta", T::kDouble, 0.6, "",
                "fedpg_br: the filter's confidence delta (V = 2 ln(2K / delta))", 0.0, 1.0, {},
                true),
      make_spec("fedpg_br.alpha", T::kDouble, 0.4, "",
                "fedpg_br: the fraction of Byzantine agents the filter tolerates (falls back "
                "to radius 2 sigma when fewer than (1 - alpha) K pass)",
                0.0, 0.5)};
  v.insert(v.end(), own.begin(), own.end());
  return v;
}

std::unique_ptr<Strategy> make_fedpg_br_strategy(const StrategyConfig& cfg) {
  return std::make_unique<FedpgBrStrategy>(cfg);
}

}  // namespace fedrl
