// `geometric_median` (SPEC 9): R approximates argmin_v sum_j ||x_j - v|| by Weiszfeld's
// iterations from the coordinate-wise median v_0:
//   v_{t+1} = sum_j w_j x_j / sum_j w_j,  w_j = 1 / max(||x_j - v_t||, 1e-8)  (agent order),
// stopping when ||v_{t+1} - v_t|| <= defense.gm_tolerance ||v_t|| or after defense.gm_iterations
// steps. Needs c > 2f.
// Example (4 inputs, a convex quadrilateral: its geometric median is where the diagonals cross):
// x0 = (0, 0), x1 = (4, 0), x2 = (4, 2), x3 = (0, 6). Diagonal x0-x2: (4t, 2t); x1-x3:
// (4 - 4s, 6s); they meet at s = 1/4, t = 3/4: R = (3, 1.5). (The start, the coordinate-wise
// median, is (2, 1).)
#include <algorithm>
#include <cmath>

#include "federation/aggregators/aggregator.hpp"

namespace fedrl {
namespace {
class GeometricMedianAggregator final : public FromMedian {
 public:
  explicit GeometricMedianAggregator(const AggregatorConfig& cfg)
      : FromMedian(cfg),
        iterations_(static_cast<int>(cfg.params.get_int("defense.gm_iterations"))),
        tolerance_(cfg.params.get_double("defense.gm_tolerance")) {}
  int min_inputs() const override { return 2 * cfg_.f + 1; }

 protected:
  void refine(const Eigen::MatrixXd& x, Eigen::Index skip, Eigen::VectorXd& v,
              double fixed_sq_norm) const override {
    Eigen::VectorXd next(v.size());
    for (int it = 0; it < iterations_; ++it) {
      next.setZero();
      double total = 0.0;
      for (Eigen::Index j = 0; j < x.cols(); ++j) {
        if (j == skip) continue;
        const double w = 1.0 / std::max((x.col(j) - v).norm(), 1e-8);
        next += w * x.col(j);
        total += w;
      }
      next /= total;
      const double change = (next - v).norm();
      const double scale = std::sqrt(fixed_sq_norm + v.squaredNorm());  // ||v_t||
      v.swap(next);
      if (change <= tolerance_ * scale) break;
    }
  }

 private:
  int iterations_;    // defense.gm_iterations
  double tolerance_;  // defense.gm_tolerance
};
}  // namespace

ParamSpecs geometric_median_params() {
  return {make_spec("defense.gm_iterations", ParamType::kInt, std::int64_t{100}, "steps",
                    "geometric_median: at most this many Weiszfeld steps", 1.0),
          make_spec("defense.gm_tolerance", ParamType::kDouble, 1e-8, "",
                    "geometric_median: stop when a step moves less than this times the "
                    "estimate's norm",
                    0.0, std::nullopt, {}, true)};
}

std::unique_ptr<Aggregator> make_geometric_median_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<GeometricMedianAggregator>(cfg);
}

}  // namespace fedrl
