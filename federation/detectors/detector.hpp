// The server's online detector (SPEC section 11), the third kind of server rule beside the
// strategy (strategy.hpp) and the aggregator (aggregator.hpp): a component registered by the name
// a scenario uses (`defense.detector`; one file each, detector_<name>.cpp). It runs at the server,
// in the event that closes a round (or answers an async or late update, or completes a
// cross-evaluation), and sees only what the server sees there: the updates that arrived and the
// cross-evaluation reports. It keeps one statistic per agent and flags an agent while its
// statistic is above a threshold; the federation records every decision (time, round, agent,
// flagged) and carries out the response (`defense.response`): `exclude` (a flagged agent's update
// enters no aggregate; it still receives replies) or `interval` (ComA-like: its communication
// interval grows while it is flagged).
//
// Most detectors are one-sided CUSUMs (Page 1954): S_j = max(0, S_j + x_j - kappa), flagged
// while S_j > h, with S_j = 0 at the start. The score x_j is what differs:
//  - cusum (cusum.cpp): the update geometry of SPEC 11;
//  - history_cusum (history_cusum.cpp): the same score over the agent's own past (SPEC 13);
//  - dnc (dnc.cpp): DnC's spectral score of the updates it removes (SPEC 13);
//  - reward_cusum (reward_cusum.cpp): the shortfall of an agent's cross-evaluated reward.
// foolsgold (foolsgold.cpp) and fldetector (fldetector.cpp) decide as their papers do (SPEC 13):
// a FoolsGold weight of 0, the high cluster of FLDetector's suspicions.
// A CUSUM is reset-free: it forgets good behaviour at the rate kappa (S_j cannot go below 0), so
// an agent that behaves well for a long time and then attacks is caught as fast as one that
// attacks from the start (Alg. 3's mean of every evaluation ever recorded is not: SPEC 4).
// Worked example of the recursion (kappa = 1.5, h = 2): scores x = 1.5, 8.5, 1.0 give
// S = 0, 7, 6.5: flagged after the second score, still flagged after the third.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "engine/registry.hpp"
#include "federation/aggregators/aggregator.hpp"

namespace fedrl {

// Every detector's own keys at their defaults (a detector reads its keys from
// DetectorConfig::params).
const ParamSet& detector_defaults();

struct DetectorConfig {
  std::string name = "none";
  int n_agents = 0;
  std::uint64_t seed = 0;  // the run's root seed, for a detector that draws (its own stream)
  // The scenario's values, where a detector reads the keys it declares (its registry entry's
  // `params`: e.g. cusum's defense.cusum_kappa and defense.cusum_h).
  ParamSet params = detector_defaults();
};

// One cross-evaluation report: the reward agent `evaluator` obtained with agent `owner`'s policy.
struct EvalReport {
  int owner;
  int evaluator;
  double reward;
};

// S_j = max(0, S_j + x_j - kappa) per agent, flagged while S_j > h.
class Cusum {
 public:
  Cusum(int n, double kappa, double h)
      : s_(static_cast<std::size_t>(n), 0.0), kappa_(kappa), h_(h) {}
  void add(int j, double x);
  double value(int j) const { return s_[static_cast<std::size_t>(j)]; }
  bool flagged(int j) const { return value(j) > h_; }

 private:
  std::vector<double> s_;
  double kappa_, h_;
};

class Detector {
 public:
  explicit Detector(DetectorConfig cfg) : cfg_(std::move(cfg)) {}
  virtual ~Detector() = default;
  const DetectorConfig& config() const { return cfg_; }
  // What it looks at: the updates of closed rounds, the cross-evaluation reports (a detector that
  // uses reports needs rounds that cross-evaluate: the coma strategy or defense.eval_every).
  virtual bool uses_updates() const { return false; }
  virtual bool uses_reports() const { return false; }
  // The updates the server holds in a closed round, or in one async or late answer (agent ids and
  // theta^-, the flagged agents' included); `fresh`: the agents whose update is new in this view,
  // the ones scored. Returns the agents it decided about (in increasing id).
  virtual std::vector<int> see_updates(const AggInputs& updates, const std::vector<int>& fresh);
  // The reports of one cross-evaluation (those that arrived). Returns the agents decided about.
  virtual std::vector<int> see_reports(const std::vector<EvalReport>& reports);
  virtual bool flagged(int agent) const = 0;
  virtual double statistic(int agent) const = 0;

 protected:
  DetectorConfig cfg_;
};

// A detector whose statistic is a Cusum of its scores (both shipped detectors).
class CusumDetector : public Detector {
 public:
  CusumDetector(DetectorConfig cfg, double kappa, double h)
      : Detector(std::move(cfg)), s_(cfg_.n_agents, kappa, h) {}
  bool flagged(int agent) const override { return s_.flagged(agent); }
  double statistic(int agent) const override { return s_.value(agent); }

 protected:
  // Adds each (agent, score) in turn; returns the agents, in increasing id.
  std::vector<int> add_scores(const std::vector<std::pair<int, double>>& scores);

 private:
  Cusum s_;
};

// The cross-sectional score of SPEC 11 (cusum.cpp): for each fresh update j in the view,
// s_j = ||theta_j - M|| / median_k ||theta_k - M||, M the coordinate-wise median of the view, in
// view order; +infinity for a non-finite distance; none if the median distance is 0 or not finite.
std::vector<std::pair<int, double>> median_distance_scores(const AggInputs& updates,
                                                           const std::vector<int>& fresh);

// FLDetector's parts (fldetector.cpp), for its tests: the L-BFGS Hessian-vector product B v from
// the pairs (s_i, y_i), oldest first (0 if it cannot be formed), and the split index of exact 1-D
// 2-means over sorted values (the least within-cluster sum of squares; ties: the smallest index).
Params lbfgs_hessian_product(const std::deque<Params>& s, const std::deque<Params>& y,
                             const Params& v);
std::size_t two_means_split(const std::vector<double>& sorted);

// The registry (the table is in detector.cpp; each detector_<name>.cpp defines its factory). The
// key's value `none` (no detector) is not a component.
using DetectorEntry = RegistryEntry<Detector, DetectorConfig>;
const std::vector<DetectorEntry>& detector_registry();
// Adds a component defined at run time (a built-in name is refused: engine/registry.hpp).
void add_detector(DetectorEntry e);
std::unique_ptr<Detector> make_detector(const DetectorConfig& cfg);  // null if unknown or none
std::vector<std::string> detector_names();                           // "none" first

}  // namespace fedrl
