#include "agents/cnn_policy.hpp"

#include <fmt/core.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "engine/check.hpp"
#include "engine/rng.hpp"

namespace fedrl {

namespace {
// Visits every (kernel tap, output position) of a convolution whose input pixel lies inside
// the image (zero padding elsewhere): f(row, col, ic, pix) with row = (ic, ky, kx) in im2col
// order, col = output position oy * ow + ox, pix = iy * w + ix the input pixel. im2col gathers
// through it, col2im scatters.
template <class Geom, class F>
void for_each_tap(const Geom& g, F&& f) {
  const int oh = g.conv_out.h, ow = g.conv_out.w;
  for (int ic = 0; ic < g.in.c; ++ic)
    for (int ky = 0; ky < g.k; ++ky)
      for (int kx = 0; kx < g.k; ++kx) {
        const int row = (ic * g.k + ky) * g.k + kx;
        for (int oy = 0; oy < oh; ++oy) {
          const int iy = oy * g.stride + ky - g.pad;
          if (iy < 0 || iy >= g.in.h) continue;
          for (int ox = 0; ox < ow; ++ox) {
            const int ix = ox * g.stride + kx - g.pad;
            if (ix < 0 || ix >= g.in.w) continue;
            f(row, oy * ow + ox, ic, iy * g.in.w + ix);
          }
        }
      }
}
}  // namespace
namespace {
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstMap = Eigen::Map<const RowMat>;
using Map = Eigen::Map<RowMat>;
}  // namespace

CnnPolicy::CnnPolicy(CnnConfig cfg) : cfg_(std::move(cfg)) {
  Shape s{cfg_.in_channels, cfg_.in_height, cfg_.in_width};
  Eigen::Index off = 0;
  for (const auto& l : cfg_.conv) {
    if (l.channels < 1 || l.kernel < 1 || l.kernel % 2 == 0 || l.stride < 1)
      throw std::invalid_argument(
          "cnn: a conv layer needs channels >= 1, an odd kernel and stride >= 1");
    ConvGeom g;
    g.in = s;
    g.k = l.kernel;
    g.stride = l.stride;
    g.pad = l.kernel / 2;
    g.pool = l.pool;
    g.conv_out = Shape{l.channels, (s.h + 2 * g.pad - g.k) / g.stride + 1,
                       (s.w + 2 * g.pad - g.k) / g.stride + 1};
    g.out = g.pool ? Shape{l.channels, g.conv_out.h / 2, g.conv_out.w / 2} : g.conv_out;
    if (g.out.h < 1 || g.out.w < 1)
      throw std::invalid_argument(
          fmt::format("cnn: the image is too small for the conv layers ({}x{})", cfg_.in_height,
                      cfg_.in_width));
    g.w_off = off;
    off += static_cast<Eigen::Index>(l.channels) * s.c * g.k * g.k;
    g.b_off = off;
    off += l.channels;
    geom_.push_back(g);
    s = g.out;
  }
  flat_ = s.c * s.h * s.w;
  FEDRL_CHECK(cfg_.hidden >= 1 && cfg_.actions >= 1);
  d1_w_ = off;
  off += static_cast<Eigen::Index>(cfg_.hidden) * flat_;
  d1_b_ = off;
  off += cfg_.hidden;
  d2_w_ = off;
  off += static_cast<Eigen::Index>(cfg_.actions) * cfg_.hidden;
  d2_b_ = off;
  off += cfg_.actions;
  theta_ = Params::Zero(off);
  const std::size_t n = geom_.size();
  ws_.input.resize(n);
  ws_.cols.resize(n);
  ws_.act.resize(n);
  ws_.argmax.resize(n);
  initialize();
}

void CnnPolicy::initialize() {
  Rng rng = Rng::stream(cfg_.init_seed, 0, "cnn_init");
  theta_.setZero();
  auto fill = [&](Eigen::Index off, Eigen::Index count, int fan_in, double gain) {
    const double a = gain * std::sqrt(6.0 / fan_in);
    for (Eigen::Index i = 0; i < count; ++i) theta_[off + i] = rng.uniform(-a, a);
  };
  for (const auto& g : geom_) {
    const int fan_in = g.in.c * g.k * g.k;
    fill(g.w_off, static_cast<Eigen::Index>(g.conv_out.c) * fan_in, fan_in, 1.0);
  }
  fill(d1_w_, static_cast<Eigen::Index>(cfg_.hidden) * flat_, flat_, 1.0);
  fill(d2_w_, static_cast<Eigen::Index>(cfg_.actions) * cfg_.hidden, cfg_.hidden, cfg_.output_gain);
}

long CnnPolicy::forward_macs() const {
  long macs = 0;
  for (const auto& g : geom_)
    macs += static_cast<long>(g.conv_out.c) * g.conv_out.h * g.conv_out.w * g.in.c * g.k * g.k;
  return macs + static_cast<long>(cfg_.hidden) * flat_ +
         static_cast<long>(cfg_.actions) * cfg_.hidden;
}

void CnnPolicy::forward(const Observation& obs) const {
  const Shape in0{cfg_.in_channels, cfg_.in_height, cfg_.in_width};
  FEDRL_CHECK_EQ(obs.features.size(), static_cast<std::size_t>(in0.c * in0.h * in0.w));
  // Input as channels x (h * w).
  Eigen::MatrixXd x(in0.c, in0.h * in0.w);
  for (int c = 0; c < in0.c; ++c)
    for (int i = 0; i < in0.h * in0.w; ++i)
      x(c, i) = obs.features[static_cast<std::size_t>(c * in0.h * in0.w + i)];
  for (std::size_t l = 0; l < geom_.size(); ++l) {
    const ConvGeom& g = geom_[l];
    ws_.input[l] = std::move(x);
    const Eigen::MatrixXd& in = ws_.input[l];
    // im2col: row (ic, ky, kx), column (oy, ox); zero padding.
    Eigen::MatrixXd& cols = ws_.cols[l];
    const int oh = g.conv_out.h, ow = g.conv_out.w;
    cols.setZero(g.in.c * g.k * g.k, oh * ow);
    for_each_tap(g, [&](int row, int col, int ic, int pix) { cols(row, col) = in(ic, pix); });
    const ConstMap wmat(theta_.data() + g.w_off, g.conv_out.c, g.in.c * g.k * g.k);
    const Eigen::Map<const Eigen::VectorXd> b(theta_.data() + g.b_off, g.conv_out.c);
    Eigen::MatrixXd& act = ws_.act[l];
    act.noalias() = wmat * cols;
    act.colwise() += b;
    act = act.cwiseMax(0.0);
    if (!g.pool) {
      x = act;
      continue;
    }
    const int ph = g.out.h, pw = g.out.w;
    x.resize(g.out.c, ph * pw);
    std::vector<int>& am = ws_.argmax[l];
    am.assign(static_cast<std::size_t>(g.out.c * ph * pw), 0);
    for (int c = 0; c < g.out.c; ++c)
      for (int py = 0; py < ph; ++py)
        for (int px = 0; px < pw; ++px) {
          int best = (2 * py) * ow + 2 * px;
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) {
              const int idx = (2 * py + dy) * ow + 2 * px + dx;
              if (act(c, idx) > act(c, best)) best = idx;
            }
          x(c, py * pw + px) = act(c, best);
          am[static_cast<std::size_t>(c * ph * pw + py * pw + px)] = best;
        }
  }
  // Flatten channel-major: flat[c * (h * w) + i] = x(c, i).
  ws_.flat.resize(flat_);
  const Eigen::Index hw = x.cols();
  for (Eigen::Index c = 0; c < x.rows(); ++c)
    for (Eigen::Index i = 0; i < hw; ++i) ws_.flat[c * hw + i] = x(c, i);
  const ConstMap w1(theta_.data() + d1_w_, cfg_.hidden, flat_);
  const Eigen::Map<const Eigen::VectorXd> b1(theta_.data() + d1_b_, cfg_.hidden);
  ws_.hidden_pre.noalias() = w1 * ws_.flat;
  ws_.hidden_pre += b1;
  ws_.hidden = ws_.hidden_pre.cwiseMax(0.0);
  const ConstMap w2(theta_.data() + d2_w_, cfg_.actions, cfg_.hidden);
  const Eigen::Map<const Eigen::VectorXd> b2(theta_.data() + d2_b_, cfg_.actions);
  ws_.logits.noalias() = w2 * ws_.hidden;
  ws_.logits += b2;
  ws_.p.resize(cfg_.actions);
  softmax(ws_.logits.data(), cfg_.actions, ws_.p.data());
}

void CnnPolicy::probabilities(const Observation& obs, Eigen::VectorXd& out) const {
  forward(obs);
  out = ws_.p;
}

void CnnPolicy::accumulate_gradient(const Observation& obs, int action, double weight,
                                    double entropy_weight, Params& grad) const {
  FEDRL_CHECK(action >= 0 && action < cfg_.actions);
  FEDRL_CHECK_EQ(grad.size(), theta_.size());
  forward(obs);
  const Eigen::VectorXd& p = ws_.p;
  // dJ/dlogits for J = weight * log p_a + entropy_weight * H, H = -sum p log p:
  // d log p_a = onehot(a) - p; dH = -p (log p + H).
  Eigen::VectorXd dz = -weight * p;
  dz[action] += weight;
  if (entropy_weight != 0.0) {
    double h = 0.0;
    for (int b = 0; b < cfg_.actions; ++b) h -= p[b] > 0 ? p[b] * std::log(p[b]) : 0.0;
    for (int b = 0; b < cfg_.actions; ++b) {
      const double lp = p[b] > 0 ? std::log(p[b]) : 0.0;
      dz[b] -= entropy_weight * p[b] * (lp + h);
    }
  }
  // Output layer.
  Map(grad.data() + d2_w_, cfg_.actions, cfg_.hidden).noalias() += dz * ws_.hidden.transpose();
  Eigen::Map<Eigen::VectorXd>(grad.data() + d2_b_, cfg_.actions) += dz;
  const ConstMap w2(theta_.data() + d2_w_, cfg_.actions, cfg_.hidden);
  Eigen::VectorXd dh = w2.transpose() * dz;
  for (int j = 0; j < cfg_.hidden; ++j)
    if (ws_.hidden_pre[j] <= 0.0) dh[j] = 0.0;
  // Hidden layer.
  Map(grad.data() + d1_w_, cfg_.hidden, flat_).noalias() += dh * ws_.flat.transpose();
  Eigen::Map<Eigen::VectorXd>(grad.data() + d1_b_, cfg_.hidden) += dh;
  const ConstMap w1(theta_.data() + d1_w_, cfg_.hidden, flat_);
  const Eigen::VectorXd dflat = w1.transpose() * dh;
  // Back through the conv layers.
  const ConvGeom& last = geom_.back();
  Eigen::MatrixXd dx(last.out.c, last.out.h * last.out.w);
  const Eigen::Index hw = dx.cols();
  for (Eigen::Index c = 0; c < dx.rows(); ++c)
    for (Eigen::Index i = 0; i < hw; ++i) dx(c, i) = dflat[c * hw + i];
  for (std::size_t l = geom_.size(); l-- > 0;) {
    const ConvGeom& g = geom_[l];
    const Eigen::MatrixXd& act = ws_.act[l];
    Eigen::MatrixXd dact;
    if (g.pool) {
      dact.setZero(act.rows(), act.cols());
      const int n = g.out.h * g.out.w;
      const std::vector<int>& am = ws_.argmax[l];
      for (int c = 0; c < g.out.c; ++c)
        for (int i = 0; i < n; ++i) dact(c, am[static_cast<std::size_t>(c * n + i)]) += dx(c, i);
    } else {
      dact = std::move(dx);
    }
    dact = (act.array() > 0.0).select(dact, 0.0);  // ReLU
    const int kk = g.in.c * g.k * g.k;
    Map(grad.data() + g.w_off, g.conv_out.c, kk).noalias() += dact * ws_.cols[l].transpose();
    Eigen::Map<Eigen::VectorXd>(grad.data() + g.b_off, g.conv_out.c) += dact.rowwise().sum();
    if (l == 0) break;
    const ConstMap wmat(theta_.data() + g.w_off, g.conv_out.c, kk);
    const Eigen::MatrixXd dcols = wmat.transpose() * dact;
    // col2im.
    dx.setZero(g.in.c, g.in.h * g.in.w);
    for_each_tap(g, [&](int row, int col, int ic, int pix) { dx(ic, pix) += dcols(row, col); });
  }
}

std::unique_ptr<Policy> CnnPolicy::clone() const { return std::make_unique<CnnPolicy>(*this); }

}  // namespace fedrl
