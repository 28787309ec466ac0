// AdAMInG (paper Sec. V-C, as SPEC section 3 corrects Eq. adaming_adv):
//   theta_l^{(k+1)-} = -lambda * mu_k, mu_k the others' mean recovered from the last exchange.
// lambda = n - 1 cancels the others' previous parameters. Before its first exchange (or if
// beta = 0) it sends the initial parameters. It is `ipm` with own knowledge.
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class AdamingAttack final : public Attack {
 public:
  using Attack::Attack;
  Params share(const AttackInput& in) override {
    return inner_product_manipulation(in, cfg_.lambda);
  }
};
}  // namespace

std::unique_ptr<Attack> make_adaming_attack(const AttackConfig& cfg) {
  return std::make_unique<AdamingAttack>(cfg);
}

}  // namespace fedrl
