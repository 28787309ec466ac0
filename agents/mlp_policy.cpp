// MlpPolicy (the formulas and the parameter layout are in mlp_policy.hpp).
//
// Per step, each dense layer is a row-major matrix-vector product in 4-lane dot products over
// rows of W; the backward pass adds the rank-1 update d a^T and W^T d as 4-lane axpys. The batch
// methods hold a block of steps feature-major (each feature's values over the block's steps
// contiguous), so the forward pass and W^T Delta are axpys over 8 steps at a time and the weight
// gradient Delta A^T is a set of dot products over the steps (blocks of 2 x 4 weights).
#include "agents/mlp_policy.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "agents/mlp_kernels.hpp"
#include "engine/check.hpp"
#include "engine/rng.hpp"

namespace fedrl {

using namespace mlp_kernels;

namespace {
constexpr double kHalfLog2Pi = 0.91893853320467274178032973640562;  // 0.5 log(2 pi)

// log softmax(y)[a]: (y_a - max) - log sum exp(y - max) for finite logits; otherwise the log of
// softmax()'s value (p: n doubles of scratch).
double log_softmax_at(const double* y, int n, int a, double* p) {
  double mx = -std::numeric_limits<double>::infinity();
  bool finite = true;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(y[i])) finite = false;
    mx = std::max(mx, y[i]);
  }
  if (!finite) {
    softmax(y, n, p);
    return std::log(p[a]);
  }
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += std::exp(y[i] - mx);
  return (y[a] - mx) - std::log(sum);
}

// dJ/dy of J = weight log p_a + entropy_weight H into dy, from p = softmax(y); then the output
// tanh's derivative if y = tanh(z).
void categorical_delta(const double* y, const double* p, int n, int action, double weight,
                       double entropy_weight, bool output_tanh, double* dy) {
  for (int b = 0; b < n; ++b) dy[b] = weight * ((b == action ? 1.0 : 0.0) - p[b]);
  if (entropy_weight != 0.0) {
    double h = 0.0;
    for (int b = 0; b < n; ++b) h -= p[b] > 0 ? p[b] * std::log(p[b]) : 0.0;
    for (int b = 0; b < n; ++b) {
      const double lp = p[b] > 0 ? std::log(p[b]) : 0.0;
      dy[b] += entropy_weight * (-p[b] * (lp + h));
    }
  }
  if (output_tanh)
    for (int b = 0; b < n; ++b) dy[b] *= 1.0 - y[b] * y[b];
}

// Gaussian: dJ/dmu of J = weight log pi(a) into dy (then the output tanh's derivative if
// mu = tanh(z)), and dJ/dlog_std added to glog.
void gaussian_delta(const double* mu, const double* log_std, const double* a, int n, double weight,
                    bool output_tanh, double* dy, double* glog) {
  for (int d = 0; d < n; ++d) {
    const double sigma = std::exp(log_std[d]);
    const double u = (a[d] - mu[d]) / sigma;
    dy[d] = weight * u / sigma;
    glog[d] += weight * (u * u - 1.0);
  }
  if (output_tanh)
    for (int d = 0; d < n; ++d) dy[d] *= 1.0 - mu[d] * mu[d];
}

double gaussian_log_prob(const double* mu, const double* log_std, const double* a, int n) {
  double lp = 0.0;
  for (int d = 0; d < n; ++d) {
    const double u = (a[d] - mu[d]) / std::exp(log_std[d]);
    lp += -0.5 * u * u - log_std[d] - kHalfLog2Pi;
  }
  return lp;
}

// The activation after layer l (l = hidden.size(): the output layer).
Act act_of(const MlpConfig& cfg, std::size_t l) {
  if (l == cfg.hidden.size()) return cfg.output_tanh ? Act::kTanh : Act::kNone;
  return cfg.activation == MlpActivation::kRelu ? Act::kRelu : Act::kTanh;
}

// Scratch of at least n doubles for this thread, kept between calls (grown, never shrunk). The
// per-step and the batch paths each have their own.
double* step_scratch(std::size_t n) {
  thread_local std::vector<double> buf;
  if (buf.size() < n) buf.resize(n);
  return buf.data();
}
double* batch_scratch(std::size_t n) {
  thread_local std::vector<double> buf;
  if (buf.size() < n) buf.resize(n);
  return buf.data();
}
}  // namespace

MlpActivation parse_mlp_activation(std::string_view name) {
  if (name == "relu") return MlpActivation::kRelu;
  if (name == "tanh") return MlpActivation::kTanh;
  throw std::invalid_argument(
      fmt::format("mlp: activation must be \"relu\" or \"tanh\", not \"{}\"", name));
}

const char* to_string(MlpActivation a) { return a == MlpActivation::kRelu ? "relu" : "tanh"; }

MlpPolicy::MlpPolicy(MlpConfig cfg) : cfg_(std::move(cfg)) {
  if (cfg_.obs_dim < 1) throw std::invalid_argument("mlp: obs_dim must be at least 1");
  for (int h : cfg_.hidden)
    if (h < 1) throw std::invalid_argument("mlp: every hidden layer needs at least 1 unit");
  if (cfg_.actions < 0 || cfg_.action_dim < 0 || (cfg_.actions > 0) == (cfg_.action_dim > 0))
    throw std::invalid_argument(
        fmt::format("mlp: exactly one of actions ({}) and action_dim ({}) must be positive",
                    cfg_.actions, cfg_.action_dim));
  out_dim_ = cfg_.actions > 0 ? cfg_.actions : cfg_.action_dim;
  std::vector<int> widths = {cfg_.obs_dim};
  widths.insert(widths.end(), cfg_.hidden.begin(), cfg_.hidden.end());
  widths.push_back(out_dim_);
  Eigen::Index off = 0;
  for (std::size_t l = 0; l + 1 < widths.size(); ++l) {
    Layer layer{widths[l], widths[l + 1], off, 0};
    off += static_cast<Eigen::Index>(layer.out) * layer.in;
    layer.b_off = off;
    off += layer.out;
    layers_.push_back(layer);
  }
  log_std_off_ = off;
  if (continuous()) off += cfg_.action_dim;
  theta_ = Params::Zero(off);
  Eigen::Index a = 0;
  for (int w : widths) {
    act_off_.push_back(a);
    a += w;
    max_width_ = std::max(max_width_, w);
  }
  sum_width_ = static_cast<int>(a);
  initialize();
}

void MlpPolicy::initialize() {
  Rng rng = Rng::stream(cfg_.init_seed, 0, "mlp_init");
  for (const Layer& l : layers_) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(l.in));
    const Eigen::Index count = static_cast<Eigen::Index>(l.out) * l.in + l.out;
    for (Eigen::Index i = 0; i < count; ++i) theta_[l.w_off + i] = rng.uniform(-bound, bound);
  }
  if (continuous()) theta_.segment(log_std_off_, cfg_.action_dim).setConstant(cfg_.log_std_init);
}

long MlpPolicy::forward_macs() const {
  long macs = 0;
  for (const Layer& l : layers_) macs += static_cast<long>(l.out) * l.in;
  return macs;
}

std::unique_ptr<Policy> MlpPolicy::clone() const { return std::make_unique<MlpPolicy>(*this); }

// ---------------------------------------------------------------------------------------------
// Per step. Scratch: [a_0 .. a_L, y | p (out_dim) | delta (max_width) | delta' (max_width)].

std::size_t MlpPolicy::step_scratch_size() const {
  return static_cast<std::size_t>(sum_width_ + out_dim_ + 2 * max_width_);
}

void MlpPolicy::forward(const Observation& obs, double* s) const {
  FEDRL_CHECK_EQ(obs.features.size(), static_cast<std::size_t>(cfg_.obs_dim));
  for (int j = 0; j < cfg_.obs_dim; ++j) s[j] = static_cast<double>(obs.features[j]);
  const double* th = theta_.data();
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const Layer& ly = layers_[l];
    double* z = s + act_off_[l + 1];
    dense_step(th + ly.w_off, th + ly.b_off, s + act_off_[l], ly.out, ly.in, z);
    activate(act_of(cfg_, l), z, ly.out);
  }
}

void MlpPolicy::backward(double* s, Params& grad) const {
  double* delta = s + sum_width_ + out_dim_;
  double* prev = delta + max_width_;
  const double* th = theta_.data();
  double* g = grad.data();
  for (std::size_t l = layers_.size(); l-- > 0;) {
    const Layer& ly = layers_[l];
    const double* a = s + act_off_[l];
    dense_step_backward(th + ly.w_off, delta, a, ly.out, ly.in, g + ly.w_off, g + ly.b_off,
                        l > 0 ? prev : nullptr);
    if (l == 0) break;
    activation_derivative(act_of(cfg_, l - 1), a, prev, ly.in);
    std::swap(delta, prev);
  }
}

void MlpPolicy::probabilities(const Observation& obs, Eigen::VectorXd& out) const {
  FEDRL_CHECK(!continuous());
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  out.resize(cfg_.actions);
  softmax(s + act_off_.back(), cfg_.actions, out.data());
}

double MlpPolicy::log_prob(const Observation& obs, int action) const {
  FEDRL_CHECK(!continuous());
  FEDRL_CHECK(action >= 0 && action < cfg_.actions);
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  return log_softmax_at(s + act_off_.back(), cfg_.actions, action, s + sum_width_);
}

int MlpPolicy::greedy_action(const Observation& obs) const {
  FEDRL_CHECK(!continuous());
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  double* p = s + sum_width_;
  softmax(s + act_off_.back(), cfg_.actions, p);
  int a = 0;
  for (int i = 1; i < cfg_.actions; ++i)
    if (p[i] > p[a]) a = i;
  return a;
}

int MlpPolicy::sample_action(const Observation& obs, Rng& rng, bool greedy) const {
  if (greedy) return greedy_action(obs);
  FEDRL_CHECK(!continuous());
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  double* p = s + sum_width_;
  softmax(s + act_off_.back(), cfg_.actions, p);
  return static_cast<int>(rng.categorical(p, static_cast<std::size_t>(cfg_.actions)));
}

void MlpPolicy::accumulate_gradient(const Observation& obs, int action, double weight,
                                    double entropy_weight, Params& grad) const {
  FEDRL_CHECK(!continuous());
  FEDRL_CHECK(action >= 0 && action < cfg_.actions);
  FEDRL_CHECK_EQ(grad.size(), theta_.size());
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  const double* y = s + act_off_.back();
  double* p = s + sum_width_;
  softmax(y, cfg_.actions, p);
  categorical_delta(y, p, cfg_.actions, action, weight, entropy_weight, cfg_.output_tanh,
                    p + cfg_.actions);
  backward(s, grad);
}

void MlpPolicy::accumulate_gradient_from(const double* probs, const Observation& obs, int action,
                                         double weight, double entropy_weight, Params& grad) const {
  FEDRL_CHECK(!continuous());
  FEDRL_CHECK(action >= 0 && action < cfg_.actions);
  FEDRL_CHECK_EQ(grad.size(), theta_.size());
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  categorical_delta(s + act_off_.back(), probs, cfg_.actions, action, weight, entropy_weight,
                    cfg_.output_tanh, s + sum_width_ + cfg_.actions);
  backward(s, grad);
}

void MlpPolicy::mean_action(const Observation& obs, double* mu) const {
  FEDRL_CHECK(continuous());
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  std::copy_n(s + act_off_.back(), cfg_.action_dim, mu);
}

void MlpPolicy::sample_continuous(const Observation& obs, Rng& rng, bool greedy, double* a) const {
  mean_action(obs, a);
  if (greedy) return;
  const double* log_std = theta_.data() + log_std_off_;
  for (int d = 0; d < cfg_.action_dim; ++d) a[d] += std::exp(log_std[d]) * rng.normal();
}

double MlpPolicy::log_prob_continuous(const Observation& obs, const double* a) const {
  FEDRL_CHECK(continuous());
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  return gaussian_log_prob(s + act_off_.back(), theta_.data() + log_std_off_, a, cfg_.action_dim);
}

void MlpPolicy::accumulate_gradient_continuous(const Observation& obs, const double* a,
                                               double weight, Params& grad) const {
  FEDRL_CHECK(continuous());
  FEDRL_CHECK_EQ(grad.size(), theta_.size());
  double* s = step_scratch(step_scratch_size());
  forward(obs, s);
  gaussian_delta(s + act_off_.back(), theta_.data() + log_std_off_, a, cfg_.action_dim, weight,
                 cfg_.output_tanh, s + sum_width_ + out_dim_, grad.data() + log_std_off_);
  backward(s, grad);
}

// ---------------------------------------------------------------------------------------------
// Batch. Scratch for a block of up to C = kBatchBlock steps, feature-major (feature k of step r at
// [k * C + r]): [A_0 .. A_L, Y (width x C each) | Delta, Delta' (max_width x C each) | one step's
// y, p and dJ/dy (out_dim each)].

Eigen::Index MlpPolicy::batch_scratch_size() const {
  return static_cast<Eigen::Index>(sum_width_ + 2 * max_width_) * kBatchBlock + 3 * out_dim_;
}

void MlpPolicy::batch_forward(const double* th, const float* obs, Eigen::Index rows,
                              double* s) const {
  const int n0 = cfg_.obs_dim;
  for (Eigen::Index r = 0; r < rows; ++r)
    for (int j = 0; j < n0; ++j) s[j * kBatchBlock + r] = static_cast<double>(obs[r * n0 + j]);
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const Layer& ly = layers_[l];
    dense_batch(th + ly.w_off, th + ly.b_off, s + act_off_[l] * kBatchBlock, ly.out, ly.in, rows,
                kBatchBlock, act_of(cfg_, l), s + act_off_[l + 1] * kBatchBlock);
  }
}

void MlpPolicy::batch_backward(const double* th, Eigen::Index rows, double* s, double* g) const {
  double* delta = s + static_cast<Eigen::Index>(sum_width_) * kBatchBlock;
  double* prev = delta + static_cast<Eigen::Index>(max_width_) * kBatchBlock;
  for (std::size_t l = layers_.size(); l-- > 0;) {
    const Layer& ly = layers_[l];
    const double* a = s + act_off_[l] * kBatchBlock;
    dense_batch_weight_grad(delta, a, ly.out, ly.in, rows, kBatchBlock, g + ly.w_off, g + ly.b_off);
    if (l == 0) break;
    dense_batch_input_grad(th + ly.w_off, delta, a, ly.out, ly.in, rows, kBatchBlock,
                           act_of(cfg_, l - 1), prev);
    std::swap(delta, prev);
  }
}

void MlpPolicy::batch_log_probs(const Params& theta, const float* obs, const int* actions,
                                Eigen::Index rows, double* out) const {
  FEDRL_CHECK(!continuous());
  FEDRL_CHECK_EQ(theta.size(), theta_.size());
  const Eigen::Index size = batch_scratch_size();
  double* s = batch_scratch(static_cast<std::size_t>(size));
  const int n = cfg_.actions;
  double* y = s + size - 3 * n;
  const double* ys = s + act_off_.back() * kBatchBlock;
  for (Eigen::Index r0 = 0; r0 < rows; r0 += kBatchBlock) {
    const Eigen::Index c = std::min<Eigen::Index>(kBatchBlock, rows - r0);
    batch_forward(theta.data(), obs + r0 * cfg_.obs_dim, c, s);
    for (Eigen::Index r = 0; r < c; ++r) {
      const int a = actions[r0 + r];
      FEDRL_CHECK(a >= 0 && a < n);
      for (int b = 0; b < n; ++b) y[b] = ys[b * kBatchBlock + r];
      out[r0 + r] = log_softmax_at(y, n, a, y + n);
    }
  }
}

void MlpPolicy::batch_log_probs_continuous(const Params& theta, const float* obs,
                                           const double* actions, Eigen::Index rows,
                                           double* out) const {
  FEDRL_CHECK(continuous());
  FEDRL_CHECK_EQ(theta.size(), theta_.size());
  const Eigen::Index size = batch_scratch_size();
  double* s = batch_scratch(static_cast<std::size_t>(size));
  const int n = cfg_.action_dim;
  double* mu = s + size - 3 * n;
  const double* ys = s + act_off_.back() * kBatchBlock;
  const double* log_std = theta.data() + log_std_off_;
  for (Eigen::Index r0 = 0; r0 < rows; r0 += kBatchBlock) {
    const Eigen::Index c = std::min<Eigen::Index>(kBatchBlock, rows - r0);
    batch_forward(theta.data(), obs + r0 * cfg_.obs_dim, c, s);
    for (Eigen::Index r = 0; r < c; ++r) {
      for (int d = 0; d < n; ++d) mu[d] = ys[d * kBatchBlock + r];
      out[r0 + r] = gaussian_log_prob(mu, log_std, actions + (r0 + r) * n, n);
    }
  }
}

void MlpPolicy::accumulate_batch_gradient(const Params& theta, const float* obs, const int* actions,
                                          const double* weights, Eigen::Index rows,
                                          double entropy_weight, Params& grad) const {
  FEDRL_CHECK(!continuous());
  FEDRL_CHECK_EQ(theta.size(), theta_.size());
  FEDRL_CHECK_EQ(grad.size(), theta_.size());
  const Eigen::Index size = batch_scratch_size();
  double* s = batch_scratch(static_cast<std::size_t>(size));
  const int n = cfg_.actions;
  double* y = s + size - 3 * n;
  double* p = y + n;
  double* dy = p + n;
  const double* ys = s + act_off_.back() * kBatchBlock;
  double* delta = s + static_cast<Eigen::Index>(sum_width_) * kBatchBlock;
  for (Eigen::Index r0 = 0; r0 < rows; r0 += kBatchBlock) {
    const Eigen::Index c = std::min<Eigen::Index>(kBatchBlock, rows - r0);
    batch_forward(theta.data(), obs + r0 * cfg_.obs_dim, c, s);
    for (Eigen::Index r = 0; r < c; ++r) {
      const int a = actions[r0 + r];
      FEDRL_CHECK(a >= 0 && a < n);
      for (int b = 0; b < n; ++b) y[b] = ys[b * kBatchBlock + r];
      softmax(y, n, p);
      categorical_delta(y, p, n, a, weights[r0 + r], entropy_weight, cfg_.output_tanh, dy);
      for (int b = 0; b < n; ++b) delta[b * kBatchBlock + r] = dy[b];
    }
    batch_backward(theta.data(), c, s, grad.data());
  }
}

void MlpPolicy::accumulate_batch_gradient_continuous(const Params& theta, const float* obs,
                                                     const double* actions, const double* weights,
                                                     Eigen::Index rows, Params& grad) const {
  FEDRL_CHECK(continuous());
  FEDRL_CHECK_EQ(theta.size(), theta_.size());
  FEDRL_CHECK_EQ(grad.size(), theta_.size());
  const Eigen::Index size = batch_scratch_size();
  double* s = batch_scratch(static_cast<std::size_t>(size));
  const int n = cfg_.action_dim;
  double* mu = s + size - 3 * n;
  double* dy = mu + n;
  const double* ys = s + act_off_.back() * kBatchBlock;
  double* delta = s + static_cast<Eigen::Index>(sum_width_) * kBatchBlock;
  const double* log_std = theta.data() + log_std_off_;
  double* glog = grad.data() + log_std_off_;
  for (Eigen::Index r0 = 0; r0 < rows; r0 += kBatchBlock) {
    const Eigen::Index c = std::min<Eigen::Index>(kBatchBlock, rows - r0);
    batch_forward(theta.data(), obs + r0 * cfg_.obs_dim, c, s);
    for (Eigen::Index r = 0; r < c; ++r) {
      for (int d = 0; d < n; ++d) mu[d] = ys[d * kBatchBlock + r];
      gaussian_delta(mu, log_std, actions + (r0 + r) * n, n, weights[r0 + r], cfg_.output_tanh, dy,
                     glog);
      for (int d = 0; d < n; ++d) delta[d * kBatchBlock + r] = dy[d];
    }
    batch_backward(theta.data(), c, s, grad.data());
  }
}

void MlpPolicy::accumulate_trajectory_gradient(const Trajectory& traj, const double* weights,
                                               double entropy_weight,
                                               const std::vector<double>* /*probs*/,
                                               Params& grad) const {
  thread_local std::vector<float> obs;
  thread_local std::vector<int> actions;
  thread_local std::vector<double> values;
  const std::size_t rows = traj.size(), d = static_cast<std::size_t>(cfg_.obs_dim);
  obs.resize(rows * d);
  for (std::size_t r = 0; r < rows; ++r) {
    FEDRL_CHECK_EQ(traj[r].obs.features.size(), d);
    std::copy(traj[r].obs.features.begin(), traj[r].obs.features.end(), obs.begin() + r * d);
  }
  const auto n = static_cast<Eigen::Index>(rows);
  if (continuous()) {
    const auto k = static_cast<std::size_t>(cfg_.action_dim);
    values.resize(rows * k);
    for (std::size_t r = 0; r < rows; ++r)
      std::copy(traj[r].value.begin(), traj[r].value.begin() + k, values.begin() + r * k);
    accumulate_batch_gradient_continuous(obs.data(), values.data(), weights, n, grad);
    return;
  }
  actions.resize(rows);
  for (std::size_t r = 0; r < rows; ++r) actions[r] = traj[r].action;
  accumulate_batch_gradient(obs.data(), actions.data(), weights, n, entropy_weight, grad);
}

}  // namespace fedrl
