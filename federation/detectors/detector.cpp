#include "federation/detectors/detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fedrl {

std::unique_ptr<Detector> make_cusum_detector(const DetectorConfig& cfg);
std::unique_ptr<Detector> make_reward_cusum_detector(const DetectorConfig& cfg);
std::unique_ptr<Detector> make_history_cusum_detector(const DetectorConfig& cfg);
std::unique_ptr<Detector> make_foolsgold_detector(const DetectorConfig& cfg);
std::unique_ptr<Detector> make_dnc_detector(const DetectorConfig& cfg);
std::unique_ptr<Detector> make_fldetector_detector(const DetectorConfig& cfg);
ParamSpecs cusum_params();
ParamSpecs reward_cusum_params();
ParamSpecs history_cusum_params();
ParamSpecs foolsgold_params();
ParamSpecs dnc_params();
ParamSpecs fldetector_params();

void Cusum::add(int j, double x) {
  double& s = s_[static_cast<std::size_t>(j)];
  s = std::max(0.0, s + x - kappa_);
}

std::vector<int> CusumDetector::add_scores(const std::vector<std::pair<int, double>>& scores) {
  std::vector<int> agents;
  for (const auto& [j, x] : scores) {
    s_.add(j, x);
    agents.push_back(j);
  }
  std::sort(agents.begin(), agents.end());
  return agents;
}

std::vector<std::pair<int, double>> median_distance_scores(const AggInputs& updates,
                                                           const std::vector<int>& fresh) {
  if (updates.empty() || fresh.empty()) return {};
  const Params m = coordinate_median(updates);
  std::vector<double> dist;
  for (const AggInput& x : updates) dist.push_back((*x.theta - m).norm());
  std::vector<double> sorted = dist;
  const double scale = median_in_place(sorted);
  if (!(scale > 0.0) || !std::isfinite(scale)) return {};
  std::vector<std::pair<int, double>> scores;
  for (std::size_t t = 0; t < updates.size(); ++t) {
    const int j = updates[t].agent;
    if (std::find(fresh.begin(), fresh.end(), j) == fresh.end()) continue;
    // An update with non-finite parameters (an overflowed attack) is as far as can be.
    scores.emplace_back(
        j, std::isnan(dist[t]) ? std::numeric_limits<double>::infinity() : dist[t] / scale);
  }
  return scores;
}

std::vector<int> Detector::see_updates(const AggInputs&, const std::vector<int>&) { return {}; }
std::vector<int> Detector::see_reports(const std::vector<EvalReport>&) { return {}; }

namespace {
// The compiled-in components, then those added at run time (add_detector).
Registry<Detector, DetectorConfig>& detector_table() {
  static Registry<Detector, DetectorConfig> table = {
      {"cusum", make_cusum_detector,
       "CUSUM of each update's distance to the round's coordinate-wise median over the median "
       "distance (defense.cusum_kappa, defense.cusum_h)",
       cusum_params},
      {"reward_cusum", make_reward_cusum_detector,
       "CUSUM of each policy's cross-evaluated reward below the round's median report "
       "(defense.reward_kappa, defense.reward_h; needs cross-evaluations)",
       reward_cusum_params},
      {"history_cusum", make_history_cusum_detector,
       "CUSUM of each update's cusum score over the agent's own baseline (the median of its past "
       "scores: defense.history_window, defense.history_kappa, defense.history_h)",
       history_cusum_params},
      {"foolsgold", make_foolsgold_detector,
       "FoolsGold (Fung et al. 2020): cosine similarity of the agents' histories of deviations "
       "from the median, pardoning, logit weights; flags weight 0 (defense.foolsgold_kappa)",
       foolsgold_params},
      {"dnc", make_dnc_detector,
       "DnC (Shejwalkar and Houmansadr 2021): squared projections on the top singular vector of "
       "centred random coordinate subsets; CUSUM of the removed updates' scores (defense.dnc_*)",
       dnc_params},
      {"fldetector", make_fldetector_detector,
       "FLDetector (Zhang et al. 2022): L-BFGS prediction error of each update from its history, "
       "averaged over a window, two-cluster split (defense.fld_window, defense.fld_ratio)",
       fldetector_params},
  };
  return table;
}
}  // namespace

const std::vector<DetectorEntry>& detector_registry() { return detector_table().entries(); }

void add_detector(DetectorEntry e) { detector_table().add(std::move(e)); }

const ParamSet& detector_defaults() {
  static const ParamSet defaults = defaults_of(registered_params(detector_registry()));
  return defaults;
}

std::unique_ptr<Detector> make_detector(const DetectorConfig& cfg) {
  return make_registered(detector_registry(), cfg.name, cfg);
}

std::vector<std::string> detector_names() {
  std::vector<std::string> out = {"none"};
  for (const std::string& n : registered_names(detector_registry())) out.push_back(n);
  return out;
}

}  // namespace fedrl
