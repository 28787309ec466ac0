// `alie`, "a little is enough" (Baruch et al. 2019, SPEC 10): theta_l^- = mu_t - z sigma_t,
// coordinate-wise, from the round's honest updates (needs omniscient knowledge). z =
// adversary.alie_z, or (negative) z_max = Phi^-1((n - s)/n) with s = floor(n/2 + 1) - f, n the
// agents and f the adversaries of the scenario. With no honest update in the round it sends the
// initial parameters.
// Example: n = 12, f = 3: s = 7 - 3 = 4, z_max = Phi^-1(8/12) = 0.4307; n = 12, f = 1: s = 6,
// z_max = Phi^-1(0.5) = 0 (ALIE then sends the honest mean). Honest (1, 0), (3, 4): mu_t = (2, 2),
// sigma_t = (sqrt 2, sqrt 8); z = 1: shares (2 - sqrt 2, 2 - sqrt 8) = (0.586, -0.828).
#include <cmath>
#include <string>

#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class AlieAttack final : public Attack {
 public:
  explicit AlieAttack(const AttackConfig& cfg)
      : Attack(cfg), z_(cfg.params.get_double("adversary.alie_z")) {}
  KnowledgeUse knowledge_use() const override { return KnowledgeUse::kOmniscient; }
  void check() const override {
    if (z_ < 0.0 && std::isinf(alie_z_max(cfg_.n_agents, cfg_.n_adversaries)))
      cfg_.params.fail("adversary.alie_z",
                       "a z >= 0: z_max = Phi^-1((n - s)/n) is infinite for n = " +
                           std::to_string(cfg_.n_agents) +
                           " agents and f = " + std::to_string(cfg_.n_adversaries) +
                           " adversaries (s = floor(n/2 + 1) - f <= 0)",
                       "a negative value (z_max)");
  }
  Params share(const AttackInput& in) override {
    if (in.honest == nullptr) return in.initial;
    const double z = z_ >= 0.0 ? z_ : alie_z_max(cfg_.n_agents, cfg_.n_adversaries);
    return in.honest->mean - z * in.honest->std;
  }

 private:
  double z_;  // adversary.alie_z (negative: z_max)
};
}  // namespace

ParamSpecs alie_params() {
  return {make_spec("adversary.alie_z", ParamType::kDouble, -1.0, "",
                    "alie: z in mu_t - z sigma_t (negative: z_max = Phi^-1((n - s)/n), "
                    "s = floor(n/2 + 1) - f, f the number of adversaries)")};
}

std::unique_ptr<Attack> make_alie_attack(const AttackConfig& cfg) {
  return std::make_unique<AlieAttack>(cfg);
}

}  // namespace fedrl
