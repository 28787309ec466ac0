// `zero_gradient` (FedPG-BR's appendix attacker, SPEC 12): sends the zero vector (under a gradient
// strategy a zero gradient; sharing parameters, zeros, which shrinks the consensus by 1/m a round:
// SPEC 3's warning).
// Example: any update of 3 values: (0, 0, 0).
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class ZeroGradientAttack final : public Attack {
 public:
  using Attack::Attack;
  Params share(const AttackInput& in) override { return Params::Zero(in.initial.size()); }
};
}  // namespace

std::unique_ptr<Attack> make_zero_gradient_attack(const AttackConfig& cfg) {
  return std::make_unique<ZeroGradientAttack>(cfg);
}

}  // namespace fedrl
