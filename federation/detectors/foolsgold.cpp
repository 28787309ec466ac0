// `foolsgold` (SPEC 13; Fung, Yoon and Beschastnikh 2020, "The Limitations of Federated Learning
// in Sybil Settings", Alg. 1). Sybils that push the same objective send alike updates over time,
// while honest agents' updates differ (in MT-FedRL by design: each learns its own task). The
// server sees parameters, not gradients, so an agent's "update" in a view is its deviation from
// the crowd: u_j = theta_j - M, M = the coordinate-wise median of the view. Per fresh agent j its
// history H_j += u_j; then over the agents with a history:
//   cs_ij = cos(H_i, H_j) (0 if either is 0),  v_i = max_{j != i} cs_ij
//   pardoning: cs_ij *= v_i / v_j where v_j > v_i and v_j > 0
//   w_i = clip(1 - max_{j != i} cs_ij, 0, 1),  w = w / max w,  w_i = 0.99 where w_i = 1
//   w_i = clip(ln(w_i / (1 - w_i)) + 0.5, 0, 1)               (the paper's logit, confidence 1)
// FoolsGold's aggregate weighs agent i by w_i. As a detector over rounds, one round's weight 0 is
// no alarm: x_i = 1 - w_i, S_i = max(0, S_i + x_i - kappa), flagged while S_i > h
// (defense.foolsgold_kappa, defense.foolsgold_h), so an agent whose weight stays 0 for about
// h / (1 - kappa) rounds is flagged. The weights are computed over every agent with a history;
// only the fresh agents of the view are scored and decided. It catches agents that send alike
// (colluders) and, by design, not a lone adversary unlike every honest agent but like none. Worked
// example (kappa 0.5, h 0.4; five agents, two parameters; M = (0, 0) in both views, so u = theta):
// view 1: (1, 0), (0, 1), (0, 0), (-1, -1), (-1, -1): cs_34 = 1, every other pair <= 0, v = 0, 0,
// 0, 1, 1; pardoning zeroes cs_03, cs_04, cs_13, cs_14; w = 1, 1, 1, 0, 0 -> 0.99, 0.99, 0.99, 0, 0
// -> logit 1, 1, 1, 0, 0; S = 0, 0, 0, 0.5, 0.5: agents 3 and 4 are flagged. View 2: agent 3 sends
// (2, 0), the others (0, 0): H = (1, 0), (0, 1), (0, 0), (1, -1), (-1, -1); cs_03 = 0.7071, cs_34 =
// 0, v = 0.7071, 0, 0, 0.7071, 0; w = 0.2929, 1, 1, 0.2929, 1 -> logit of 0.2929: ln(0.4142) + 0.5
// = -0.381 -> 0; weights 0, 1, 1, 0, 1; S = 0.5, 0, 0, 1, 0: agents 0 and 3 are flagged, agent 4 is
// cleared.
#include <algorithm>
#include <cmath>

#include "federation/detectors/detector.hpp"

namespace fedrl {
namespace {
class FoolsGold final : public CusumDetector {
 public:
  explicit FoolsGold(const DetectorConfig& cfg)
      : CusumDetector(cfg, cfg.params.get_double("defense.foolsgold_kappa"),
                      cfg.params.get_double("defense.foolsgold_h")),
        history_(static_cast<std::size_t>(cfg.n_agents)),
        weight_(static_cast<std::size_t>(cfg.n_agents), 1.0) {}
  bool uses_updates() const override { return true; }
  std::vector<int> see_updates(const AggInputs& updates, const std::vector<int>& fresh) override {
    if (updates.empty() || fresh.empty()) return {};
    const Params m = coordinate_median(updates);
    for (const AggInput& x : updates) {
      if (std::find(fresh.begin(), fresh.end(), x.agent) == fresh.end()) continue;
      Params& h = history_[static_cast<std::size_t>(x.agent)];
      Params u = *x.theta - m;
      // A non-finite update (an overflowed attack) adds nothing it could compare.
      if (!u.allFinite()) u.setZero();
      if (h.size() == 0)
        h = std::move(u);
      else
        h += u;
    }
    std::vector<int> agents;
    for (int j = 0; j < cfg_.n_agents; ++j)
      if (history_[static_cast<std::size_t>(j)].size() > 0) agents.push_back(j);
    const std::size_t c = agents.size();
    if (c < 2) return {};
    std::vector<double> norm(c);
    for (std::size_t a = 0; a < c; ++a) norm[a] = history_[agents[a]].norm();
    std::vector<std::vector<double>> cs(c, std::vector<double>(c, 0.0));
    for (std::size_t a = 0; a < c; ++a)
      for (std::size_t b = a + 1; b < c; ++b) {
        const double d = norm[a] * norm[b];
        const double v = d > 0.0 ? history_[agents[a]].dot(history_[agents[b]]) / d : 0.0;
        cs[a][b] = cs[b][a] = v;
      }
    std::vector<double> vmax(c, -1.0);
    for (std::size_t a = 0; a < c; ++a)
      for (std::size_t b = 0; b < c; ++b)
        if (a != b) vmax[a] = std::max(vmax[a], cs[a][b]);
    for (std::size_t a = 0; a < c; ++a)
      for (std::size_t b = 0; b < c; ++b)
        if (a != b && vmax[b] > vmax[a] && vmax[b] > 0.0) cs[a][b] *= vmax[a] / vmax[b];
    std::vector<double> w(c);
    double top = 0.0;
    for (std::size_t a = 0; a < c; ++a) {
      double most = -1.0;
      for (std::size_t b = 0; b < c; ++b)
        if (a != b) most = std::max(most, cs[a][b]);
      w[a] = std::clamp(1.0 - most, 0.0, 1.0);
      top = std::max(top, w[a]);
    }
    for (std::size_t a = 0; a < c; ++a) {
      double x = top > 0.0 ? w[a] / top : 0.0;
      if (x >= 1.0) x = 0.99;
      const double logit = x > 0.0 ? std::log(x / (1.0 - x)) + 0.5 : 0.0;
      weight_[static_cast<std::size_t>(agents[a])] = std::clamp(logit, 0.0, 1.0);
    }
    // Only the fresh agents are scored and decided (a decision is about an update that came).
    std::vector<std::pair<int, double>> scores;
    for (int j : agents)
      if (std::find(fresh.begin(), fresh.end(), j) != fresh.end())
        scores.emplace_back(j, 1.0 - weight_[static_cast<std::size_t>(j)]);
    return add_scores(scores);
  }
  // The agent's FoolsGold weight in the last view, in [0, 1] (1 before it has a history).
  double weight(int agent) const { return weight_[static_cast<std::size_t>(agent)]; }

 private:
  std::vector<Params> history_;
  std::vector<double> weight_;
};
}  // namespace

ParamSpecs foolsgold_params() {
  return {make_spec("defense.foolsgold_kappa", ParamType::kDouble, 0.5, "",
                    "foolsgold: drift subtracted from each round's 1 - weight (weight 0: 1)", 0.0),
          make_spec("defense.foolsgold_h", ParamType::kDouble, 5.0, "",
                    "foolsgold: an agent is flagged while its sum S exceeds h", 0.0, std::nullopt,
                    {}, true)};
}

std::unique_ptr<Detector> make_foolsgold_detector(const DetectorConfig& cfg) {
  return std::make_unique<FoolsGold>(cfg);
}

}  // namespace fedrl
