// The MLP policy's kernels (mlp_policy.cpp): dense layers per step and over blocks of steps, their
// backward passes and activations. Only mlp_policy.cpp includes this header.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace fedrl::mlp_kernels {

// --- Kernels. Fixed-size Eigen arrays give 2-, 4- or 8-lane arithmetic that the compiler maps to
// SIMD registers; each lane is an independent IEEE operation and every sum runs in the order
// written here, so the results depend neither on the SIMD width nor on alignment. The small loops
// over N accumulators are unrolled so that the accumulators stay in registers.
using Lanes2 = Eigen::Array<double, 2, 1>;
using Lanes4 = Eigen::Array<double, 4, 1>;
using Lanes8 = Eigen::Array<double, 8, 1>;
template <class L>
using In = Eigen::Map<const L>;
template <class L>
using Out = Eigen::Map<L>;

// The sum of the lanes: v0 + v1; (v0 + v2) + (v1 + v3); for 8 lanes, that of v_k + v_{k+4}.
inline double lane_sum(const Lanes2& v) { return v[0] + v[1]; }
inline double lane_sum(const Lanes4& v) {
  const Lanes2 h = v.head<2>() + v.tail<2>();
  return h[0] + h[1];
}
inline double lane_sum(const Lanes8& v) { return lane_sum(Lanes4(v.head<4>() + v.tail<4>())); }

// y[k] += alpha * x[k] for k < n.
inline void axpy(double alpha, const double* x, double* y, int n) {
  int k = 0;
  for (; k + 4 <= n; k += 4) Out<Lanes4>(y + k) += alpha * In<Lanes4>(x + k);
  for (; k < n; ++k) y[k] += alpha * x[k];
}

enum class Act { kNone, kRelu, kTanh };

// The activation in place on n values. relu(z) = z < 0 ? 0 : z (so NaN stays NaN).
inline void activate(Act act, double* z, Eigen::Index n) {
  if (act == Act::kRelu) {
    Eigen::Index k = 0;
    for (; k + 4 <= n; k += 4) Out<Lanes4>(z + k) = In<Lanes4>(z + k).max(0.0);
    for (; k < n; ++k) z[k] = z[k] < 0.0 ? 0.0 : z[k];
  } else if (act == Act::kTanh) {
    for (Eigen::Index k = 0; k < n; ++k) z[k] = std::tanh(z[k]);
  }
}

// delta[k] *= act'(z_k) for k < n, given the activation's outputs a = act(z): relu' = 1{a > 0}
// (a masked delta becomes +0), tanh' = 1 - a^2.
inline void activation_derivative(Act act, const double* a, double* delta, Eigen::Index n) {
  if (act == Act::kRelu) {
    for (Eigen::Index k = 0; k < n; ++k) {  // branch-free: a unit is on or off at random
      const std::uint64_t keep = std::uint64_t{0} - static_cast<std::uint64_t>(a[k] > 0.0);
      delta[k] = std::bit_cast<double>(std::bit_cast<std::uint64_t>(delta[k]) & keep);
    }
  } else if (act == Act::kTanh) {
    Eigen::Index k = 0;
    for (; k + 4 <= n; k += 4)
      Out<Lanes4>(delta + k) *= 1.0 - In<Lanes4>(a + k) * In<Lanes4>(a + k);
    for (; k < n; ++k) delta[k] *= 1.0 - a[k] * a[k];
  }
}

// One step, N rows of z = W x + b (W row-major, `in` columns): z_n = (lane_sum of the 4-lane dot
// product of W_n and x over the first in - in % 4 inputs, then the other inputs in order) + b_n.
template <int N>
inline void dense_step_rows(const double* w, const double* b, const double* x, int in, double* z) {
  const int in4 = in - in % 4;
  Lanes4 s[N];
#pragma GCC unroll 4
  for (int n = 0; n < N; ++n) s[n].setZero();
  for (int j = 0; j < in4; j += 4) {
    const In<Lanes4> xj(x + j);
#pragma GCC unroll 4
    for (int n = 0; n < N; ++n) s[n] += In<Lanes4>(w + n * in + j) * xj;
  }
#pragma GCC unroll 4
  for (int n = 0; n < N; ++n) {
    double t = lane_sum(s[n]);
    for (int j = in4; j < in; ++j) t += w[n * in + j] * x[j];
    z[n] = t + b[n];
  }
}

inline void dense_step(const double* w, const double* b, const double* x, int out, int in,
                       double* z) {
  int i = 0;
  for (; i + 4 <= out; i += 4) dense_step_rows<4>(w + Eigen::Index{i} * in, b + i, x, in, z + i);
  if (i + 2 <= out) {
    dense_step_rows<2>(w + Eigen::Index{i} * in, b + i, x, in, z + i);
    i += 2;
  }
  if (i < out) dense_step_rows<1>(w + Eigen::Index{i} * in, b + i, x, in, z + i);
}

// One step, backward through a layer: gW += d a^T, gb += d and, if prev is not null,
// prev = W^T d (prev_j = sum_i W_ij d_i, in the order of i, from 0).
inline void dense_step_backward(const double* w, const double* d, const double* a, int out, int in,
                                double* gw, double* gb, double* prev) {
  if (prev != nullptr) std::fill_n(prev, in, 0.0);
  for (int i = 0; i < out; ++i) {
    axpy(d[i], a, gw + Eigen::Index{i} * in, in);
    gb[i] += d[i];
    if (prev != nullptr) axpy(d[i], w + Eigen::Index{i} * in, prev, in);
  }
}

// The batch kernels work on a block of c steps stored feature-major: feature k of step r at
// [k * ld + r].
//
// N rows of Z = W A + b: Z_n[r] = b_n + W_n0 A_0[r] + W_n1 A_1[r] + ... (in input order), then the
// activation.
template <int N>
inline void dense_batch_rows(const double* w, const double* b, const double* a, int in,
                             Eigen::Index c, Eigen::Index ld, Act act, double* z) {
  const Eigen::Index c8 = c - c % 8;
  for (Eigen::Index r = 0; r < c8; r += 8) {
    Lanes8 s[N];
#pragma GCC unroll 4
    for (int n = 0; n < N; ++n) s[n].setConstant(b[n]);
    for (int j = 0; j < in; ++j) {
      const In<Lanes8> aj(a + j * ld + r);
#pragma GCC unroll 4
      for (int n = 0; n < N; ++n) s[n] += w[n * in + j] * aj;
    }
#pragma GCC unroll 4
    for (int n = 0; n < N; ++n) {
      if (act == Act::kRelu) s[n] = s[n].max(0.0);
      Out<Lanes8>(z + n * ld + r) = s[n];
    }
  }
  for (Eigen::Index r = c8; r < c; ++r)
    for (int n = 0; n < N; ++n) {
      double t = b[n];
      for (int j = 0; j < in; ++j) t += w[n * in + j] * a[j * ld + r];
      z[n * ld + r] = act == Act::kRelu && t < 0.0 ? 0.0 : t;
    }
  if (act == Act::kTanh)
    for (int n = 0; n < N; ++n) activate(Act::kTanh, z + n * ld, c);
}

inline void dense_batch(const double* w, const double* b, const double* a, int out, int in,
                        Eigen::Index c, Eigen::Index ld, Act act, double* z) {
  int i = 0;
  for (; i + 2 <= out; i += 2)
    dense_batch_rows<2>(w + Eigen::Index{i} * in, b + i, a, in, c, ld, act, z + i * ld);
  if (i < out) dense_batch_rows<1>(w + Eigen::Index{i} * in, b + i, a, in, c, ld, act, z + i * ld);
}

// g[m * stride + n] += sum_r d_m[r] x_n[r] for M vectors d_m = d + m * ld and N vectors
// x_n = x + n * ld, r < c: L-lane partial sums over the first c - c % L steps (lane_sum), then the
// other steps in order.
template <int M, int N, class L>
inline void dot_block(const double* d, const double* x, Eigen::Index c, Eigen::Index ld, double* g,
                      Eigen::Index stride) {
  constexpr int kL = L::SizeAtCompileTime;
  const Eigen::Index cl = c - c % kL;
  L s[M][N];
#pragma GCC unroll 4
  for (int m = 0; m < M; ++m)
#pragma GCC unroll 4
    for (int n = 0; n < N; ++n) s[m][n].setZero();
  for (Eigen::Index r = 0; r < cl; r += kL) {
    L dm[M];
#pragma GCC unroll 4
    for (int m = 0; m < M; ++m) dm[m] = In<L>(d + m * ld + r);
#pragma GCC unroll 4
    for (int n = 0; n < N; ++n) {
      const L xn = In<L>(x + n * ld + r);
#pragma GCC unroll 4
      for (int m = 0; m < M; ++m) s[m][n] += dm[m] * xn;
    }
  }
#pragma GCC unroll 4
  for (int m = 0; m < M; ++m)
#pragma GCC unroll 4
    for (int n = 0; n < N; ++n) {
      double t = lane_sum(s[m][n]);
      for (Eigen::Index r = cl; r < c; ++r) t += d[m * ld + r] * x[n * ld + r];
      g[m * stride + n] += t;
    }
}

// Backward through a layer: gW_ij += sum_r D_i[r] A_j[r] (dot_block's order, on blocks of 2 x 4
// weights) and gb_i += sum_r D_i[r] (8-lane partial sums, lane_sum, then the other steps).
inline void dense_batch_weight_grad(const double* d, const double* a, int out, int in,
                                    Eigen::Index c, Eigen::Index ld, double* gw, double* gb) {
  for (int i = 0; i < out; i += 2) {
    const double* di = d + i * ld;
    double* gwi = gw + Eigen::Index{i} * in;
    int j = 0;
    if (i + 1 < out) {
      for (; j + 4 <= in; j += 4) dot_block<2, 4, Lanes2>(di, a + j * ld, c, ld, gwi + j, in);
      for (; j < in; ++j) dot_block<2, 1, Lanes2>(di, a + j * ld, c, ld, gwi + j, in);
    } else {
      for (; j + 4 <= in; j += 4) dot_block<1, 4, Lanes2>(di, a + j * ld, c, ld, gwi + j, in);
      for (; j < in; ++j) dot_block<1, 1, Lanes2>(di, a + j * ld, c, ld, gwi + j, in);
    }
  }
  const Eigen::Index c8 = c - c % 8;
  for (int i = 0; i < out; ++i) {
    const double* di = d + i * ld;
    Lanes8 s = Lanes8::Zero();
    for (Eigen::Index r = 0; r < c8; r += 8) s += In<Lanes8>(di + r);
    double t = lane_sum(s);
    for (Eigen::Index r = c8; r < c; ++r) t += di[r];
    gb[i] += t;
  }
}

// N rows of P = W^T D: P_n[r] = sum_i W_in D_i[r] (in the order of i, from 0); w points at the
// first of the N columns of W (row-major, `in` columns).
template <int N>
inline void input_grad_rows(const double* w, const double* d, int out, int in, Eigen::Index c,
                            Eigen::Index ld, double* p) {
  const Eigen::Index c8 = c - c % 8;
  for (Eigen::Index r = 0; r < c8; r += 8) {
    Lanes8 s[N];
#pragma GCC unroll 4
    for (int n = 0; n < N; ++n) s[n].setZero();
    for (int i = 0; i < out; ++i) {
      const In<Lanes8> di(d + i * ld + r);
#pragma GCC unroll 4
      for (int n = 0; n < N; ++n) s[n] += w[Eigen::Index{i} * in + n] * di;
    }
#pragma GCC unroll 4
    for (int n = 0; n < N; ++n) Out<Lanes8>(p + n * ld + r) = s[n];
  }
  for (Eigen::Index r = c8; r < c; ++r)
    for (int n = 0; n < N; ++n) {
      double t = 0.0;
      for (int i = 0; i < out; ++i) t += w[Eigen::Index{i} * in + n] * d[i * ld + r];
      p[n * ld + r] = t;
    }
}

// Backward into a layer's input: P = (W^T D) .* act'(A), A the layer's input (act's outputs).
inline void dense_batch_input_grad(const double* w, const double* d, const double* a, int out,
                                   int in, Eigen::Index c, Eigen::Index ld, Act act, double* p) {
  int j = 0;
  for (; j + 2 <= in; j += 2) input_grad_rows<2>(w + j, d, out, in, c, ld, p + j * ld);
  if (j < in) input_grad_rows<1>(w + j, d, out, in, c, ld, p + j * ld);
  for (j = 0; j < in; ++j) activation_derivative(act, a + j * ld, p + j * ld, c);
}

}  // namespace fedrl::mlp_kernels
