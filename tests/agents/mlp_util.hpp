// Helpers shared by the MLP policy's tests (mlp_policy_test.cpp, mlp_learning_test.cpp): random
// observations and parameters, a plain re-implementation of the forward pass, central finite
// differences, random batches of steps.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>
#include <vector>

#include "agents/mlp_policy.hpp"
#include "engine/rng.hpp"

using namespace fedrl;

namespace fedrl::mlptest {

inline constexpr double kHalfLog2Pi = 0.91893853320467274178032973640562;

inline Observation random_obs(int dim, Rng& rng) {
  Observation o;
  for (int j = 0; j < dim; ++j) o.features.push_back(static_cast<float>(rng.uniform(-2.0, 2.0)));
  return o;
}

inline MlpConfig discrete(int obs_dim, std::vector<int> hidden, MlpActivation act, bool output_tanh,
                          int actions) {
  MlpConfig c;
  c.obs_dim = obs_dim;
  c.hidden = std::move(hidden);
  c.activation = act;
  c.output_tanh = output_tanh;
  c.actions = actions;
  c.action_dim = 0;
  return c;
}

inline MlpConfig gaussian(int obs_dim, std::vector<int> hidden, MlpActivation act, bool output_tanh,
                          int action_dim) {
  MlpConfig c = discrete(obs_dim, std::move(hidden), act, output_tanh, 0);
  c.action_dim = action_dim;
  return c;
}

// Parameters away from the initialisation: every weight and bias uniform in +-scale, every
// log-std in [-1, 0.5).
inline void randomize(MlpPolicy& p, std::uint64_t seed, double scale) {
  Rng rng(seed);
  for (Eigen::Index i = 0; i < p.log_std_offset(); ++i) p.params()[i] = rng.uniform(-scale, scale);
  for (Eigen::Index i = p.log_std_offset(); i < p.num_params(); ++i)
    p.params()[i] = rng.uniform(-1.0, 0.5);
}

// The documented forward pass written plainly from the documented layout: the output layer's
// values y (the logits, or the Gaussian mean), and the smallest |z| of a hidden ReLU pre-activation
// (how close the point is to a kink).
inline std::vector<double> reference_output(const MlpConfig& c, const Params& th,
                                            const Observation& o, double* min_relu_z = nullptr) {
  std::vector<double> a(o.features.begin(), o.features.end());
  std::vector<int> widths = c.hidden;
  widths.push_back(c.actions > 0 ? c.actions : c.action_dim);
  Eigen::Index off = 0;
  double min_z = std::numeric_limits<double>::infinity();
  for (std::size_t l = 0; l < widths.size(); ++l) {
    const int in = static_cast<int>(a.size()), out = widths[l];
    std::vector<double> z(static_cast<std::size_t>(out));
    for (int i = 0; i < out; ++i) {
      long double s = 0;  // a different summation from the policy's
      for (int j = 0; j < in; ++j) s += static_cast<long double>(th[off + i * in + j]) * a[j];
      z[i] = static_cast<double>(s);
    }
    off += static_cast<Eigen::Index>(out) * in;
    for (int i = 0; i < out; ++i) z[i] += th[off + i];
    off += out;
    const bool hidden = l + 1 < widths.size();
    for (double& v : z) {
      if (hidden && c.activation == MlpActivation::kRelu) {
        min_z = std::min(min_z, std::abs(v));
        v = std::max(v, 0.0);
      } else if (hidden || c.output_tanh) {
        v = std::tanh(v);
      }
    }
    a = z;
  }
  if (min_relu_z != nullptr) *min_relu_z = min_z;
  return a;
}

inline std::vector<double> softmax_of(const std::vector<double>& y) {
  const double mx = *std::max_element(y.begin(), y.end());
  double sum = 0;
  for (double v : y) sum += std::exp(v - mx);
  std::vector<double> p;
  for (double v : y) p.push_back(std::exp(v - mx) / sum);
  return p;
}

// J(theta) = weight * log pi(a|s) + entropy_weight * H(pi(.|s)), from probabilities().
inline double discrete_objective(const MlpPolicy& p, const Observation& o, int a, double weight,
                                 double ent) {
  Eigen::VectorXd pr;
  p.probabilities(o, pr);
  double h = 0;
  for (Eigen::Index b = 0; b < pr.size(); ++b) h -= pr[b] * std::log(pr[b]);
  return weight * std::log(pr[a]) + ent * h;
}

// The largest error of g against central differences of J on every parameter, component i
// measured relative to max(|g_i|, 1e-3 max_k |g_k|) (components far below the gradient's scale
// carry only absolute information).
template <class J>
inline double max_fd_error(MlpPolicy& p, const Params& g, J&& objective) {
  const double h = 1e-5;
  const double scale = std::max(1e-3 * g.cwiseAbs().maxCoeff(), 1e-10);
  double worst = 0;
  for (Eigen::Index i = 0; i < p.num_params(); ++i) {
    const double keep = p.params()[i];
    p.params()[i] = keep + h;
    const double hp = p.params()[i] - keep;
    const double up = objective();
    p.params()[i] = keep - h;
    const double hm = keep - p.params()[i];
    const double down = objective();
    p.params()[i] = keep;
    const double fd = (up - down) / (hp + hm);
    worst = std::max(worst, std::abs(fd - g[i]) / std::max(std::abs(g[i]), scale));
  }
  return worst;
}

// Central differences against accumulate_gradient at several parameters, observations and
// actions; returns the largest error seen.
inline double discrete_fd_worst(const MlpConfig& c, double scale) {
  MlpPolicy p(c);
  double worst = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    randomize(p, 100 + seed, scale);
    Rng rng(seed);
    for (int k = 0; k < 3; ++k) {
      const Observation o = random_obs(c.obs_dim, rng);
      double min_z = 0;
      reference_output(c, p.params(), o, &min_z);
      REQUIRE(min_z > 1e-3);  // no ReLU kink within the differences' reach
      const int a = static_cast<int>(rng.uniform_int(static_cast<std::uint64_t>(c.actions)));
      const double weight = rng.uniform(-2.0, 2.0);
      const double ent = k == 0 ? 0.0 : rng.uniform(0.1, 1.0);
      Params g = Params::Zero(p.num_params());
      p.accumulate_gradient(o, a, weight, ent, g);
      worst = std::max(
          worst, max_fd_error(p, g, [&] { return discrete_objective(p, o, a, weight, ent); }));
    }
  }
  return worst;
}

inline double gaussian_fd_worst(const MlpConfig& c, double scale) {
  MlpPolicy p(c);
  double worst = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    randomize(p, 200 + seed, scale);
    Rng rng(seed);
    for (int k = 0; k < 3; ++k) {
      const Observation o = random_obs(c.obs_dim, rng);
      double min_z = 0;
      reference_output(c, p.params(), o, &min_z);
      REQUIRE(min_z > 1e-3);
      std::vector<double> a;
      for (int d = 0; d < c.action_dim; ++d) a.push_back(rng.uniform(-1.5, 1.5));
      const double weight = rng.uniform(-2.0, 2.0);
      Params g = Params::Zero(p.num_params());
      p.accumulate_gradient_continuous(o, a.data(), weight, g);
      worst = std::max(
          worst, max_fd_error(p, g, [&] { return weight * p.log_prob_continuous(o, a.data()); }));
    }
  }
  return worst;
}

// R steps of random observations, actions and weights for a policy.
struct Steps {
  std::vector<Observation> obs;
  std::vector<float> rows;  // R x obs_dim
  std::vector<int> actions;
  std::vector<double> cont;  // R x action_dim
  std::vector<double> weights;
};

inline Steps random_steps(const MlpPolicy& p, int rows, std::uint64_t seed) {
  Rng rng(seed);
  Steps s;
  for (int r = 0; r < rows; ++r) {
    s.obs.push_back(random_obs(p.config().obs_dim, rng));
    s.rows.insert(s.rows.end(), s.obs.back().features.begin(), s.obs.back().features.end());
    if (!p.continuous()) s.actions.push_back(static_cast<int>(rng.uniform_int(p.num_actions())));
    for (int d = 0; d < p.action_dim(); ++d) s.cont.push_back(rng.uniform(-1.5, 1.5));
    s.weights.push_back(rng.uniform(-3.0, 3.0));
  }
  return s;
}

// The batch gradient against the sum of the per-step ones, which differ only in rounding (the
// batch sums run in another order): relative to the largest component, by at most 1e-12
// (observed: 2e-15); component i, by at most 1e-11 sum_r |g_r,i|, which still sees one wrong
// small component (observed: 2e-13, where a single step's backward pass cancels digits).
inline void check_batch_gradient(const MlpPolicy& p, const Steps& s, double ent) {
  const Eigen::Index n = p.num_params();
  const int rows = static_cast<int>(s.weights.size());
  Params sum = Params::Zero(n), magnitude = Params::Zero(n), one(n);
  for (int r = 0; r < rows; ++r) {
    one.setZero();
    if (p.continuous())
      p.accumulate_gradient_continuous(s.obs[r], s.cont.data() + r * p.action_dim(), s.weights[r],
                                       one);
    else
      p.accumulate_gradient(s.obs[r], s.actions[r], s.weights[r], ent, one);
    sum += one;
    magnitude += one.cwiseAbs();
  }
  Params batch = Params::Constant(n, 0.25);  // accumulates onto what grad holds
  if (p.continuous())
    p.accumulate_batch_gradient_continuous(s.rows.data(), s.cont.data(), s.weights.data(), rows,
                                           batch);
  else
    p.accumulate_batch_gradient(s.rows.data(), s.actions.data(), s.weights.data(), rows, ent,
                                batch);
  batch.array() -= 0.25;
  if (rows == 0) {
    CHECK(batch == sum);
    return;
  }
  double worst = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    worst = std::max(worst, std::abs(batch[i] - sum[i]) / std::max(magnitude[i], 1e-300));
  CHECK(worst < 1e-11);
  CHECK((batch - sum).cwiseAbs().maxCoeff() < 1e-12 * sum.cwiseAbs().maxCoeff());
}

inline void check_batch_log_probs(const MlpPolicy& p, const Steps& s) {
  const int rows = static_cast<int>(s.weights.size());
  std::vector<double> lp(static_cast<std::size_t>(rows), 7.0);
  if (p.continuous())
    p.batch_log_probs_continuous(s.rows.data(), s.cont.data(), rows, lp.data());
  else
    p.batch_log_probs(s.rows.data(), s.actions.data(), rows, lp.data());
  for (int r = 0; r < rows; ++r) {
    const double step = p.continuous()
                            ? p.log_prob_continuous(s.obs[r], s.cont.data() + r * p.action_dim())
                            : p.log_prob(s.obs[r], s.actions[r]);
    CHECK(std::abs(lp[r] - step) <= 1e-12 * std::max(1.0, std::abs(step)));
  }
}

inline Params gradient(const MlpPolicy& p, const Observation& o, int a, double w, double ent) {
  Params g = Params::Zero(p.num_params());
  p.accumulate_gradient(o, a, w, ent, g);
  return g;
}

}  // namespace fedrl::mlptest
