// `sign_flip` (SPEC 10): trains honestly (from the server's replies) and sends its own update
// reversed and scaled: theta_l^- = theta^+_prev - lambda (theta_local - theta^+_prev), where
// theta^+_prev is its last reply (the initial parameters before any) and theta_local its
// parameters after local training. lambda = 1 reflects theta_local through theta^+_prev.
// Example: theta^+_prev = (1, 1), theta_local = (3, 0), lambda = 2: (1, 1) - 2 (2, -1) = (-3, 3).
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class SignFlipAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  Params share(const AttackInput& in) override {
    const Params& prev = in.exchanged ? in.last_received : in.initial;
    return prev - cfg_.lambda * (in.own - prev);
  }
};
}  // namespace

std::unique_ptr<Attack> make_sign_flip_attack(const AttackConfig& cfg) {
  return std::make_unique<SignFlipAttack>(cfg);
}

}  // namespace fedrl
