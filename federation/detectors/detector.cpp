#include "federation/detectors/detector.hpp"

#include <algorithm>

namespace fedrl {

std::unique_ptr<Detector> make_cusum_detector(const DetectorConfig& cfg);
std::unique_ptr<Detector> make_reward_cusum_detector(const DetectorConfig& cfg);
ParamSpecs cusum_params();
ParamSpecs reward_cusum_params();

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

std::vector<int> Detector::see_updates(const AggInputs&, const std::vector<int>&) { return {}; }
std::vector<int> Detector::see_reports(const std::vector<EvalReport>&) { return {}; }

const std::vector<DetectorEntry>& detector_registry() {
  static const std::vector<DetectorEntry> table = {
      {"cusum", make_cusum_detector,
       "CUSUM of each update's distance to the round's coordinate-wise median over the median "
       "distance (defense.cusum_kappa, defense.cusum_h)",
       cusum_params},
      {"reward_cusum", make_reward_cusum_detector,
       "CUSUM of each policy's cross-evaluated reward below the round's median report "
       "(defense.reward_kappa, defense.reward_h; needs cross-evaluations)",
       reward_cusum_params},
  };
  return table;
}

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
