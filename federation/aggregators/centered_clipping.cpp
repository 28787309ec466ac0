// `centered_clipping` (Karimireddy et al. 2021, SPEC 9): from v = the coordinate-wise median,
// L = defense.clip_iterations times
//   v += (1/c) sum_j (x_j - v) min(1, tau / ||x_j - v||)   (agent order; a zero difference adds 0),
// tau = defense.tau, or (0) the median of ||x_j - v|| at the start. Needs c > 2f.
// Example (4 inputs, tau = 1, L = 3): x0 = (0, 7), x1 = (0, 7), x2 = (1, 7), x3 = (10, 7).
// v = (0.5, 7). Step 1: differences -0.5, -0.5, 0.5, 9.5 (clipped to 1): sum 0.5, v = 0.625.
// Step 2: -0.625, -0.625, 0.375, 1: sum 0.125, v = 0.65625. Step 3: -0.65625, -0.65625,
// 0.34375, 1: sum 0.03125, v = 0.6640625. R = (0.6640625, 7). (The mean: 2.75; the median 0.5.)
// Default tau: the distances 0.5, 0.5, 0.5, 9.5 have median 0.5; every step sums to 0: R = (0.5,
// 7).
#include <algorithm>

#include "federation/aggregators/aggregator.hpp"

namespace fedrl {
namespace {
class CenteredClippingAggregator final : public FromMedian {
 public:
  explicit CenteredClippingAggregator(const AggregatorConfig& cfg)
      : FromMedian(cfg),
        tau_(cfg.params.get_double("defense.tau")),
        iterations_(static_cast<int>(cfg.params.get_int("defense.clip_iterations"))) {}
  int min_inputs() const override { return 2 * cfg_.f + 1; }

 protected:
  void refine(const Eigen::MatrixXd& x, Eigen::Index skip, Eigen::VectorXd& v,
              double) const override {
    const double c = static_cast<double>(x.cols() - (skip >= 0 ? 1 : 0));
    double tau = tau_;
    if (tau <= 0.0) {
      std::vector<double> dist;
      for (Eigen::Index j = 0; j < x.cols(); ++j)
        if (j != skip) dist.push_back((x.col(j) - v).norm());
      tau = median_in_place(dist);
    }
    Eigen::VectorXd step(v.size()), diff(v.size());
    for (int it = 0; it < iterations_; ++it) {
      step.setZero();
      for (Eigen::Index j = 0; j < x.cols(); ++j) {
        if (j == skip) continue;
        diff = x.col(j) - v;
        const double norm = diff.norm();
        if (norm > 0.0) step += std::min(1.0, tau / norm) * diff;
      }
      v += step / c;
    }
  }

 private:
  double tau_;      // defense.tau (0: the median distance)
  int iterations_;  // defense.clip_iterations, L
};
}  // namespace

ParamSpecs centered_clipping_params() {
  return {make_spec("defense.tau", ParamType::kDouble, 0.0, "",
                    "centered_clipping: clipping radius (0: the median distance of the inputs to "
                    "the coordinate-wise median)",
                    0.0),
          make_spec("defense.clip_iterations", ParamType::kInt, std::int64_t{3}, "steps",
                    "centered_clipping: clipping steps L", 1.0)};
}

std::unique_ptr<Aggregator> make_centered_clipping_aggregator(const AggregatorConfig& cfg) {
  return std::make_unique<CenteredClippingAggregator>(cfg);
}

}  // namespace fedrl
