// `dnc` (SPEC 13; Shejwalkar and Houmansadr 2021, "Manipulating the Byzantine", Divide-and-
// Conquer, Alg. 2). In a view of c updates, for each of T iterations (defense.dnc_iterations):
// draw b of the d coordinates at random (defense.dnc_dims; all of them when d <= b), centre the
// updates on their mean over those coordinates, X (c x b); with v the top right singular vector
// of X, each update's score is its squared projection (x_j - mean) . v; the ceil(c_f f) highest
// scores are removed (defense.dnc_c, and f = defense.dnc_f, 0 meaning the largest minority
// floor((c - 1) / 2)). DnC's good set is what no iteration removed. As a detector over rounds:
// agent j's round score is x_j = its mean score over the iterations / the median of those means
// if some iteration removed it, else 0, and
//   S_j = max(0, S_j + x_j - kappa), flagged while S_j > h        (defense.dnc_kappa, dnc_h)
// so an agent removed once by chance is not flagged, and one removed with a score far above the
// typical one is. Coordinates come from the detector's own stream (Rng::stream(seed, 0, "dnc")),
// drawn in the order the views come: the same run gives the same subsets. The top singular vector
// is that of X^T X, from the top eigenvector u of the c x c matrix X X^T (v = X^T u / ||X^T u||,
// so the score of j is lambda u_j^2).
// Worked example (one iteration, all coordinates, f = 1, c_f = 1, kappa 3, h 10; five agents,
// two parameters): (0, 1), (0, -1), (1, 0), (-1, 0), (6, 0): mean (1.2, 0); centred first
// coordinates -1.2, -1.2, -0.2, -2.2, 4.8, second 1, -1, 0, 0, 0; X^T X = diag(30.8, 2), v = (1,
// 0); scores 1.44, 1.44, 0.04, 4.84, 23.04; agent 4 removed; median score 1.44, x_4 = 16, S_4 = 13:
// flagged; the others score 0.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/rng.hpp"
#include "federation/detectors/detector.hpp"

namespace fedrl {
namespace {
class DnC final : public CusumDetector {
 public:
  explicit DnC(const DetectorConfig& cfg)
      : CusumDetector(cfg, cfg.params.get_double("defense.dnc_kappa"),
                      cfg.params.get_double("defense.dnc_h")),
        iterations_(static_cast<int>(cfg.params.get_int("defense.dnc_iterations"))),
        dims_(static_cast<std::size_t>(cfg.params.get_int("defense.dnc_dims"))),
        f_(static_cast<int>(cfg.params.get_int("defense.dnc_f"))),
        filter_(cfg.params.get_double("defense.dnc_c")),
        rng_(Rng::stream(cfg.seed, 0, "dnc")) {}
  bool uses_updates() const override { return true; }
  std::vector<int> see_updates(const AggInputs& updates, const std::vector<int>& fresh) override {
    const std::size_t c = updates.size();
    if (c < 3 || fresh.empty()) return {};
    const std::size_t d = static_cast<std::size_t>(updates.front().theta->size());
    const int f = f_ > 0 ? f_ : static_cast<int>((c - 1) / 2);
    const std::size_t drop = std::min<std::size_t>(
        (c - 1) / 2, static_cast<std::size_t>(std::ceil(filter_ * static_cast<double>(f))));
    std::vector<double> mean_score(c, 0.0);
    std::vector<char> removed(c, 0);
    std::vector<std::size_t> coords(d);
    for (int it = 0; it < iterations_; ++it) {
      for (std::size_t t = 0; t < d; ++t) coords[t] = t;
      const std::size_t b = std::min(d, dims_);
      if (b < d) {  // a uniform b-subset: the first b of a partial Fisher-Yates shuffle
        for (std::size_t t = 0; t < b; ++t)
          std::swap(coords[t], coords[t + rng_.uniform_int(d - t)]);
        std::sort(coords.begin(), coords.begin() + static_cast<std::ptrdiff_t>(b));
      }
      Eigen::MatrixXd x(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(b));
      for (std::size_t r = 0; r < c; ++r)
        for (std::size_t t = 0; t < b; ++t) {
          const double v = (*updates[r].theta)[static_cast<Eigen::Index>(coords[t])];
          x(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(t)) = std::isfinite(v) ? v : 0;
        }
      x.rowwise() -= x.colwise().mean();
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(x * x.transpose());
      const Eigen::Index top = static_cast<Eigen::Index>(c) - 1;  // eigenvalues ascend
      const double lambda = std::max(0.0, eig.eigenvalues()[top]);
      std::vector<double> score(c);
      for (std::size_t r = 0; r < c; ++r) {
        const double u = eig.eigenvectors()(static_cast<Eigen::Index>(r), top);
        score[r] = lambda * u * u;
        mean_score[r] += score[r] / iterations_;
      }
      // The `drop` highest scores (ties: the lowest agent id first, as the view is in agent order).
      std::vector<std::size_t> order(c);
      for (std::size_t r = 0; r < c; ++r) order[r] = r;
      std::stable_sort(order.begin(), order.end(),
                       [&](std::size_t a, std::size_t b) { return score[a] > score[b]; });
      for (std::size_t r = 0; r < drop; ++r) removed[order[r]] = 1;
    }
    for (std::size_t r = 0; r < c; ++r)
      if (!std::isfinite(updates[r].theta->sum())) {
        removed[r] = 1;
        mean_score[r] = std::numeric_limits<double>::infinity();
      }
    std::vector<double> sorted = mean_score;
    const double med = median_in_place(sorted);
    std::vector<std::pair<int, double>> steps;
    for (std::size_t r = 0; r < c; ++r) {
      const int j = updates[r].agent;
      if (std::find(fresh.begin(), fresh.end(), j) == fresh.end()) continue;
      double x = 0.0;
      if (removed[r]) x = med > 0.0 ? mean_score[r] / med : std::numeric_limits<double>::infinity();
      steps.emplace_back(j, x);
    }
    return add_scores(steps);
  }

 private:
  int iterations_;
  std::size_t dims_;
  int f_;
  double filter_;
  Rng rng_;
};
}  // namespace

ParamSpecs dnc_params() {
  return {
      make_spec("defense.dnc_iterations", ParamType::kInt, std::int64_t{5}, "",
                "dnc: iterations, each on its own random subset of coordinates", 1.0),
      make_spec("defense.dnc_dims", ParamType::kInt, std::int64_t{10000}, "coordinates",
                "dnc: coordinates drawn per iteration (all of them when the policy has fewer)",
                1.0),
      make_spec("defense.dnc_f", ParamType::kInt, std::int64_t{1}, "agents",
                "dnc: adversaries assumed per view (0: the largest minority, floor((c - 1) / "
                "2) of c updates)",
                0.0),
      make_spec("defense.dnc_c", ParamType::kDouble, 1.0, "",
                "dnc: filtering fraction; ceil(dnc_c x f) updates removed per iteration (at "
                "most floor((c - 1) / 2))",
                0.0),
      make_spec("defense.dnc_kappa", ParamType::kDouble, 3.0, "",
                "dnc: drift subtracted from a removed update's score over the median score", 0.0),
      make_spec("defense.dnc_h", ParamType::kDouble, 10.0, "",
                "dnc: an agent is flagged while its sum S exceeds h", 0.0, std::nullopt, {}, true)};
}

std::unique_ptr<Detector> make_dnc_detector(const DetectorConfig& cfg) {
  return std::make_unique<DnC>(cfg);
}

}  // namespace fedrl
