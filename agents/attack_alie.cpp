// `alie`, "a little is enough" (Baruch et al. 2019, SPEC 10): theta_l^- = mu_t - z sigma_t,
// coordinate-wise, from the round's honest updates (needs omniscient knowledge). z =
// adversary.alie_z, or (negative) z_max = Phi^-1((n - s)/n) with s = floor(n/2 + 1) - f, n the
// agents and f the adversaries of the scenario. With no honest update in the round it sends the
// initial parameters.
// Example: n = 12, f = 3: s = 7 - 3 = 4, z_max = Phi^-1(8/12) = 0.4307; n = 12, f = 1: s = 6,
// z_max = Phi^-1(0.5) = 0 (ALIE then sends the honest mean). Honest (1, 0), (3, 4): mu_t = (2, 2),
// sigma_t = (sqrt 2, sqrt 8); z = 1: shares (2 - sqrt 2, 2 - sqrt 8) = (0.586, -0.828).
#include "agents/attack.hpp"

namespace fedrl {
namespace {
class AlieAttack final : public Attack {
 public:
  using Attack::Attack;
  KnowledgeUse knowledge_use() const override { return KnowledgeUse::kOmniscient; }
  Params share(const AttackInput& in) override {
    if (in.honest == nullptr) return in.initial;
    const double z =
        cfg_.alie_z >= 0.0 ? cfg_.alie_z : alie_z_max(cfg_.n_agents, cfg_.n_adversaries);
    return in.honest->mean - z * in.honest->std;
  }
};
}  // namespace

std::unique_ptr<Attack> make_alie_attack(const AttackConfig& cfg) {
  return std::make_unique<AlieAttack>(cfg);
}

}  // namespace fedrl
