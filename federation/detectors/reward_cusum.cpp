// `reward_cusum` (SPEC 11, a sequential test on cross-evaluated rewards). In a cross-evaluation,
// agent e runs agent j's shared policy in its own environment and reports reward r_j; with
// med = the median of the reports that arrived,
//   x_j = med - r_j                          (how far j's policy falls short of a typical one)
// S_j = max(0, S_j + x_j - kappa), flagged while S_j > h (defense.reward_kappa, defense.reward_h;
// reward units). Relative to the round's median, so it needs no reward level from the user and
// follows the federation as it learns; reset-free, so a policy that turns bad late is caught
// (unlike Alg. 3's mean of all evaluations). An adversary that fakes its reports (the paper's
// secondary attack) lowers the reward of the one policy it evaluates per round: kappa must exceed
// that average push for honest agents not to drift up. A policy whose report was lost is not
// scored. Evaluations come from the strategy (ComA) or from defense.eval_every.
// Worked example (kappa = 0.5, h = 1): reports 1.0, 0.5, -1.0, 1.5 (agents 0-3): med = 0.75,
// shortfalls -0.25, 0.25, 1.75, -0.75, S = 0, 0, 1.25, 0: agent 2 is flagged. Next reports 1.0,
// 1.0, 0.0, 1.0: med = 1, S = 0, 0, 1.75, 0: still flagged.
#include <algorithm>

#include "federation/detectors/detector.hpp"

namespace fedrl {
namespace {
class RewardCusum final : public CusumDetector {
 public:
  explicit RewardCusum(const DetectorConfig& cfg)
      : CusumDetector(cfg, cfg.params.get_double("defense.reward_kappa"),
                      cfg.params.get_double("defense.reward_h")) {}
  bool uses_reports() const override { return true; }
  std::vector<int> see_reports(const std::vector<EvalReport>& reports) override {
    if (reports.empty()) return {};
    std::vector<double> r;
    for (const EvalReport& e : reports) r.push_back(e.reward);
    const double med = median_in_place(r);
    std::vector<std::pair<int, double>> scores;
    for (const EvalReport& e : reports) scores.emplace_back(e.owner, med - e.reward);
    return add_scores(scores);
  }
};
}  // namespace

ParamSpecs reward_cusum_params() {
  return {make_spec("defense.reward_kappa", ParamType::kDouble, 1.0, "reward",
                    "reward_cusum: drift subtracted from each shortfall below the round's median "
                    "report",
                    0.0),
          make_spec("defense.reward_h", ParamType::kDouble, 2.0, "reward",
                    "reward_cusum: an agent is flagged while its sum S exceeds h", 0.0,
                    std::nullopt, {}, true)};
}

std::unique_ptr<Detector> make_reward_cusum_detector(const DetectorConfig& cfg) {
  return std::make_unique<RewardCusum>(cfg);
}

}  // namespace fedrl
