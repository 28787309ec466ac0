// `fldetector` (SPEC 13; Zhang, Fang, Wang, Jia and Gong 2022, "FLDetector: Defending Federated
// Learning Against Model Poisoning Attacks via Detecting Malicious Clients", Alg. 1-2). An honest
// agent's update is predictable from its history: g_t ~ g_{t-1} + H (w_t - w_{t-1}), with H the
// Hessian of the loss around the global model, estimated by L-BFGS from the global model's recent
// steps; a poisoned update is not. In a view t the server holds parameters: the global model is
// the crowd w_t = M_{t-1} (the coordinate-wise median of the previous view, what the agents start
// from) and agent j's update is g_j = theta_j - M_{t-1}. With the last N pairs (N =
// defense.fld_window) s_t = M_{t-1} - M_{t-2}, y_t = median_j g_j(t) - median_j g_j(t-1), the
// Hessian-vector product B v is the compact L-BFGS form (Byrd, Nocedal and Schnabel 1994, as in
// FLDetector's code): with A = S^T Y = L + D + R (strictly lower, diagonal, upper), sigma =
// y_N . s_N / s_N . s_N,
//   B v = sigma v - [sigma S, Y] [[sigma S^T S, L], [L^T, -D]]^-1 [sigma S^T v; Y^T v]
// (B v = 0 before two views, or when that system is singular). Per fresh agent j with an earlier
// update: the prediction error e_j = ||g_j - (g_j^prev + B (M_{t-1} - w_j^prev))||, normalised by
// the median of the agents' latest errors (FLDetector divides by their sum; the median is robust
// to the attackers' own errors and gives a typical agent 1); the suspicion s_j = the mean of its
// last N normalised errors. Once two or more agents have N errors: the suspicions are split in two
// clusters (1-D 2-means, exact: the split of the sorted values with the least within-cluster sum
// of squares; ties: the first), and the high cluster is flagged if it is a minority and its mean
// is at least defense.fld_ratio times the low cluster's (FLDetector's gap statistic decides
// whether there is an attack at all; this ratio is its deterministic stand-in). FLDetector removes
// that cluster at once; as a detector over rounds, x_j = 1 in the high cluster, else 0, and
// S_j = max(0, S_j + x_j - kappa), flagged while S_j > h (defense.fld_kappa, defense.fld_h).
// Worked example of B (one parameter, one pair s = 2, y = 1): sigma = 0.5, the system is
// [[0.5 * 4, 0], [0, -2]] p = [0.5 * 2 v; v], p = (0.5 v, -0.5 v), B v = 0.5 v - (0.5 * 2 * 0.5 v
// - 0.5 v) = 0.5 v: the secant y / s. Worked example of the split (ratio 2): suspicions 1, 1.2,
// 0.8, 5 (agents 0-3): sorted 0.8, 1, 1.2, 5, best split {0.8, 1, 1.2} | {5} (within SS 0.08),
// 5 >= 2 x 1: agent 3 is in the high cluster, x = 0, 0, 0, 1 (kappa 0.5: S_3 = 0.5).
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>

#include "federation/detectors/detector.hpp"

namespace fedrl {

// The compact L-BFGS form of the pairs (s_i, y_i), oldest first (the formula above), factorised
// once for every product taken from it; B v = 0 if it cannot be formed.
namespace {
class LbfgsProduct {
 public:
  LbfgsProduct(const std::deque<Params>& s, const std::deque<Params>& y) {
    const Eigen::Index n = static_cast<Eigen::Index>(s.size());
    if (n == 0 || !(s.back().squaredNorm() > 0.0)) return;
    n_ = n;
    sm_.resize(s.back().size(), n);
    ym_.resize(s.back().size(), n);
    for (Eigen::Index i = 0; i < n; ++i) {
      sm_.col(i) = s[static_cast<std::size_t>(i)];
      ym_.col(i) = y[static_cast<std::size_t>(i)];
    }
    sigma_ = y.back().dot(s.back()) / s.back().squaredNorm();
    const Eigen::MatrixXd a = sm_.transpose() * ym_;
    Eigen::MatrixXd l = Eigen::MatrixXd::Zero(n, n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < i; ++j) l(i, j) = a(i, j);
    Eigen::MatrixXd m(2 * n, 2 * n);
    m.topLeftCorner(n, n) = sigma_ * (sm_.transpose() * sm_);
    m.topRightCorner(n, n) = l;
    m.bottomLeftCorner(n, n) = l.transpose();
    m.bottomRightCorner(n, n) = -Eigen::MatrixXd(a.diagonal().asDiagonal());
    lu_.compute(m);
    ok_ = lu_.isInvertible();
  }
  Params operator()(const Params& v) const {
    if (!ok_) return Params::Zero(v.size());
    Eigen::VectorXd rhs(2 * n_);
    rhs.head(n_) = sigma_ * (sm_.transpose() * v);
    rhs.tail(n_) = ym_.transpose() * v;
    const Eigen::VectorXd p = lu_.solve(rhs);
    Params out = sigma_ * v - sigma_ * (sm_ * p.head(n_)) - ym_ * p.tail(n_);
    if (!out.allFinite()) return Params::Zero(v.size());
    return out;
  }

 private:
  Eigen::Index n_ = 0;
  Eigen::MatrixXd sm_, ym_;
  double sigma_ = 0.0;
  Eigen::FullPivLU<Eigen::MatrixXd> lu_;
  bool ok_ = false;
};
}  // namespace

Params lbfgs_hessian_product(const std::deque<Params>& s, const std::deque<Params>& y,
                             const Params& v) {
  return LbfgsProduct(s, y)(v);
}

// The split of 1-D 2-means: the index k (1 <= k < size) such that sorted[0..k) | sorted[k..) has
// the least within-cluster sum of squares; ties: the smallest k.
std::size_t two_means_split(const std::vector<double>& sorted) {
  std::size_t best = 1;
  double best_ss = std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k < sorted.size(); ++k) {
    double ss = 0.0;
    for (const auto& [lo, hi] : {std::pair{std::size_t{0}, k}, std::pair{k, sorted.size()}}) {
      double mean = 0.0;
      for (std::size_t t = lo; t < hi; ++t) mean += sorted[t];
      mean /= static_cast<double>(hi - lo);
      for (std::size_t t = lo; t < hi; ++t) ss += (sorted[t] - mean) * (sorted[t] - mean);
    }
    if (ss < best_ss) {
      best_ss = ss;
      best = k;
    }
  }
  return best;
}

namespace {
class FLDetector final : public CusumDetector {
 public:
  explicit FLDetector(const DetectorConfig& cfg)
      : CusumDetector(cfg, cfg.params.get_double("defense.fld_kappa"),
                      cfg.params.get_double("defense.fld_h")),
        window_(static_cast<std::size_t>(cfg.params.get_int("defense.fld_window"))),
        ratio_(cfg.params.get_double("defense.fld_ratio")),
        agents_(static_cast<std::size_t>(cfg.n_agents)) {}
  bool uses_updates() const override { return true; }
  std::vector<int> see_updates(const AggInputs& updates, const std::vector<int>& fresh) override {
    if (updates.empty() || fresh.empty()) return {};
    const Params m = coordinate_median(updates);
    if (!prev_m_) {  // no global model to measure updates against yet
      prev_m_ = m;
      return {};
    }
    const Params& w = *prev_m_;
    // This view's updates, and the global pair (s, y) it gives.
    AggInputs gs;
    std::vector<Params> g(updates.size());
    for (std::size_t t = 0; t < updates.size(); ++t) {
      g[t] = *updates[t].theta - w;
      if (!g[t].allFinite()) g[t] = Params::Constant(w.size(), 0.0);
      if (std::find(fresh.begin(), fresh.end(), updates[t].agent) != fresh.end())
        gs.push_back(AggInput{updates[t].agent, &g[t]});
    }
    score(updates, fresh, g, w);
    if (!gs.empty()) {
      Params gbar = coordinate_median(gs);
      if (prev_w_ && prev_gbar_) {
        s_.push_back(w - *prev_w_);
        y_.push_back(gbar - *prev_gbar_);
        if (s_.size() > window_) {
          s_.pop_front();
          y_.pop_front();
        }
      }
      prev_gbar_ = std::move(gbar);
      prev_w_ = w;
    }
    prev_m_ = m;
    return decide(fresh);
  }
  // The agent's suspicion (mean normalised prediction error over its window; 0 before any).
  double suspicion(int agent) const {
    const auto& e = agents_[static_cast<std::size_t>(agent)].errors;
    if (e.empty()) return 0.0;
    double sum = 0.0;
    for (double x : e) sum += x;
    return sum / static_cast<double>(e.size());
  }

 private:
  struct History {
    std::optional<Params> g, w;  // its last update and the global model it was measured against
    double raw = -1.0;           // its latest raw prediction error (-1: none yet)
    std::deque<double> errors;   // its last normalised errors
  };

  // Each fresh agent's prediction error, normalised, into its window.
  void score(const AggInputs& updates, const std::vector<int>& fresh, const std::vector<Params>& g,
             const Params& w) {
    std::vector<std::size_t> scored;
    const LbfgsProduct b(s_, y_);
    for (std::size_t t = 0; t < updates.size(); ++t) {
      const int j = updates[t].agent;
      if (std::find(fresh.begin(), fresh.end(), j) == fresh.end()) continue;
      History& h = agents_[static_cast<std::size_t>(j)];
      if (h.g) {
        const Params predicted = *h.g + b(w - *h.w);
        h.raw = (g[t] - predicted).norm();
        scored.push_back(t);
      }
      h.g = g[t];
      h.w = w;
    }
    std::vector<double> latest;
    for (const History& h : agents_)
      if (h.raw >= 0.0) latest.push_back(h.raw);
    if (latest.empty()) return;
    const double med = median_in_place(latest);
    for (std::size_t t : scored) {
      History& h = agents_[static_cast<std::size_t>(updates[t].agent)];
      const double x = med > 0.0 ? h.raw / med : (h.raw > 0.0 ? 1e300 : 1.0);
      h.errors.push_back(x);
      if (h.errors.size() > window_) h.errors.pop_front();
    }
  }

  // The two-cluster split over the agents with a full window; scores the fresh ones among them.
  std::vector<int> decide(const std::vector<int>& fresh) {
    std::vector<std::pair<double, int>> sus;
    for (int j = 0; j < cfg_.n_agents; ++j)
      if (agents_[static_cast<std::size_t>(j)].errors.size() >= window_)
        sus.emplace_back(suspicion(j), j);
    if (sus.size() < 2) return {};
    std::stable_sort(sus.begin(), sus.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<double> v;
    for (const auto& p : sus) v.push_back(p.first);
    const std::size_t k = two_means_split(v);
    double lo = 0.0, hi = 0.0;
    for (std::size_t t = 0; t < v.size(); ++t) (t < k ? lo : hi) += v[t];
    lo /= static_cast<double>(k);
    hi /= static_cast<double>(v.size() - k);
    const bool attack = 2 * (v.size() - k) < v.size() && hi >= ratio_ * lo;
    // Only the fresh agents are scored and decided (a decision is about an update that came).
    std::vector<std::pair<int, double>> scores;
    for (std::size_t t = 0; t < sus.size(); ++t)
      if (std::find(fresh.begin(), fresh.end(), sus[t].second) != fresh.end())
        scores.emplace_back(sus[t].second, attack && t >= k ? 1.0 : 0.0);
    std::sort(scores.begin(), scores.end());
    return add_scores(scores);
  }

  std::size_t window_;
  double ratio_;
  std::vector<History> agents_;
  std::optional<Params> prev_m_, prev_w_, prev_gbar_;
  std::deque<Params> s_, y_;
};
}  // namespace

ParamSpecs fldetector_params() {
  return {make_spec("defense.fld_window", ParamType::kInt, std::int64_t{10}, "updates",
                    "fldetector: L-BFGS pairs kept, and prediction errors averaged into an "
                    "agent's suspicion",
                    1.0),
          make_spec("defense.fld_ratio", ParamType::kDouble, 2.0, "",
                    "fldetector: the high cluster of suspicions counts if a minority and at "
                    "least this many times the low cluster's mean",
                    1.0),
          make_spec("defense.fld_kappa", ParamType::kDouble, 0.5, "",
                    "fldetector: drift subtracted from each round's membership of the high "
                    "cluster (1 in it, 0 out)",
                    0.0),
          make_spec("defense.fld_h", ParamType::kDouble, 2.0, "",
                    "fldetector: an agent is flagged while its sum S exceeds h", 0.0, std::nullopt,
                    {}, true)};
}

std::unique_ptr<Detector> make_fldetector_detector(const DetectorConfig& cfg) {
  return std::make_unique<FLDetector>(cfg);
}

}  // namespace fedrl
