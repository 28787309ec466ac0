// `ipm`, inner-product manipulation (Xie et al. 2020, SPEC 10): theta_l^- = -lambda * mu
// (lambda is the paper's epsilon). Omniscient: mu = mu_t, the mean of the round's honest updates;
// own: mu recovered from the last exchange (then it is AdAMInG). With nothing to know yet (no
// exchange; no honest update in the round) it sends the initial parameters.
// Example (omniscient, lambda = 0.5): honest (2, 0) and (0, 4): mu_t = (1, 2), shares (-0.5, -1).
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class IpmAttack final : public Attack {
 public:
  using Attack::Attack;
  KnowledgeUse knowledge_use() const override { return KnowledgeUse::kEither; }
  Params share(const AttackInput& in) override {
    if (omniscient() && in.honest == nullptr) return in.initial;
    return inner_product_manipulation(in, cfg_.lambda);
  }
};
}  // namespace

std::unique_ptr<Attack> make_ipm_attack(const AttackConfig& cfg) {
  return std::make_unique<IpmAttack>(cfg);
}

}  // namespace fedrl
