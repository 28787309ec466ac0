// `cusum` (SPEC 11, update geometry). In a view of the updates the server holds (a closed round,
// or one async or late answer), M = the coordinate-wise median of all of them and
//   s_j = ||theta_j - M|| / median_k ||theta_k - M||
// for each fresh update j (its score: 1 for a typical update, large for one far from the crowd);
// S_j = max(0, S_j + s_j - kappa), flagged while S_j > h (defense.cusum_kappa, defense.cusum_h).
// A view whose median distance is 0 (more than half the updates equal M) or not finite scores no
// one; an update with a non-finite distance scores +infinity.
// Worked example (one parameter, kappa = 1.5, h = 2): round 1 updates 0, 1, 2, 10: M = 1.5,
// distances 1.5, 0.5, 0.5, 8.5, median 1, scores 1.5, 0.5, 0.5, 8.5, S = 0, 0, 0, 7: agent 3 is
// flagged. Round 2 updates 0, 1, 2, 1: M = 1, distances 1, 0, 1, 0, median 0.5, scores 2, 0, 2, 0,
// S = 0.5, 0, 0.5, 5.5: agent 3 is still flagged, agents 0 and 2 are not.
#include "federation/detectors/detector.hpp"

namespace fedrl {
namespace {
class UpdateCusum final : public CusumDetector {
 public:
  explicit UpdateCusum(const DetectorConfig& cfg)
      : CusumDetector(cfg, cfg.params.get_double("defense.cusum_kappa"),
                      cfg.params.get_double("defense.cusum_h")) {}
  bool uses_updates() const override { return true; }
  std::vector<int> see_updates(const AggInputs& updates, const std::vector<int>& fresh) override {
    return add_scores(median_distance_scores(updates, fresh));
  }
};
}  // namespace

ParamSpecs cusum_params() {
  return {make_spec("defense.cusum_kappa", ParamType::kDouble, 5.0, "",
                    "cusum: drift subtracted from each update's score (a typical update scores 1)",
                    0.0),
          make_spec("defense.cusum_h", ParamType::kDouble, 10.0, "",
                    "cusum: an agent is flagged while its sum S exceeds h", 0.0, std::nullopt, {},
                    true)};
}

std::unique_ptr<Detector> make_cusum_detector(const DetectorConfig& cfg) {
  return std::make_unique<UpdateCusum>(cfg);
}

}  // namespace fedrl
