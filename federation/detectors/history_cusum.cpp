// `history_cusum` (SPEC 13): the cusum of SPEC 11 with each agent compared with its own history
// instead of with a fixed drift. Honest agents in MT-FedRL differ by design (each learns its own
// task), so an agent whose update always lies twice as far from the crowd as the median one is
// not suspect for that; one whose distance jumps against its own past is. Per view, as cusum:
// M = the coordinate-wise median of the updates, s_j = ||theta_j - M|| / median_k ||theta_k - M||
// for each fresh update j. Agent j's baseline b_j = the median of its last W scores taken while it
// was not flagged (defense.history_window); its first W scores only fill the baseline. After that
//   x_j = s_j / b_j,   S_j = max(0, S_j + x_j - kappa),   flagged while S_j > h
// (defense.history_kappa, defense.history_h). It catches a change in an agent's behaviour (an
// attack that starts after the agent has been honest for W updates); an agent that attacks from
// its first update sets its own baseline and is never flagged by this test: the cross-sectional
// cusum is the one for that. A view whose median distance is 0 or not finite scores no one; a
// non-finite distance scores +infinity; a baseline of 0 gives x_j = +infinity if s_j > 0, else 1.
// Worked example (W = 2, kappa = 2, h = 3; one parameter, four agents): views 1 and 2 are
// 0, 1, 2, 10 and 0, 1, 2, 1 (scores 1.5, 0.5, 0.5, 8.5 and 2, 0, 2, 0; cusum.cpp's example) and
// fill the baselines: b = 1.75, 0.25, 1.25, 4.25, S = 0. View 3: 0, 1, 2, 41: M = 1.5, distances
// 1.5, 0.5, 0.5, 39.5, median 1, scores 1.5, 0.5, 0.5, 39.5: x = 0.857, 2, 0.4, 9.294, S = 0, 0,
// 0, 7.294: agent 3 is flagged (its baseline stays 4.25: a flagged score does not enter it).
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "federation/detectors/detector.hpp"

namespace fedrl {
namespace {
class HistoryCusum final : public CusumDetector {
 public:
  explicit HistoryCusum(const DetectorConfig& cfg)
      : CusumDetector(cfg, cfg.params.get_double("defense.history_kappa"),
                      cfg.params.get_double("defense.history_h")),
        window_(static_cast<std::size_t>(cfg.params.get_int("defense.history_window"))),
        past_(static_cast<std::size_t>(cfg.n_agents)) {}
  bool uses_updates() const override { return true; }
  std::vector<int> see_updates(const AggInputs& updates, const std::vector<int>& fresh) override {
    const std::vector<std::pair<int, double>> scores = median_distance_scores(updates, fresh);
    std::vector<std::pair<int, double>> steps;
    std::vector<int> decided;
    for (const auto& [j, s] : scores) {
      std::deque<double>& past = past_[static_cast<std::size_t>(j)];
      if (past.size() < window_) {  // filling the baseline: no test yet
        past.push_back(s);
        continue;
      }
      std::vector<double> sorted(past.begin(), past.end());
      const double b = median_in_place(sorted);
      const double x = b > 0.0 ? s / b : (s > 0.0 ? std::numeric_limits<double>::infinity() : 1.0);
      steps.emplace_back(j, x);
    }
    decided = add_scores(steps);
    for (const auto& [j, x] : steps) {
      if (flagged(j)) continue;  // a flagged score does not enter the baseline
      std::deque<double>& past = past_[static_cast<std::size_t>(j)];
      const auto it = std::find_if(scores.begin(), scores.end(),
                                   [j = j](const auto& p) { return p.first == j; });
      past.push_back(it->second);
      past.pop_front();
    }
    return decided;
  }

 private:
  std::size_t window_;
  std::vector<std::deque<double>> past_;
};
}  // namespace

ParamSpecs history_cusum_params() {
  return {make_spec("defense.history_kappa", ParamType::kDouble, 5.0, "",
                    "history_cusum: drift subtracted from each score over the agent's own "
                    "baseline (a score like its past is 1)",
                    0.0),
          make_spec("defense.history_h", ParamType::kDouble, 10.0, "",
                    "history_cusum: an agent is flagged while its sum S exceeds h", 0.0,
                    std::nullopt, {}, true),
          make_spec("defense.history_window", ParamType::kInt, std::int64_t{20}, "updates",
                    "history_cusum: an agent's baseline is the median of its last this many "
                    "unflagged scores (the first this many only fill it)",
                    1.0)};
}

std::unique_ptr<Detector> make_history_cusum_detector(const DetectorConfig& cfg) {
  return std::make_unique<HistoryCusum>(cfg);
}

}  // namespace fedrl
