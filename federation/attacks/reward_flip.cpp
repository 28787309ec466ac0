// `reward_flip` (FedPG-BR's reward-flipping attacker, SPEC 10): trains on -r (every reward of its
// episodes negated before its REINFORCE update; its environment is unchanged), from the server's
// replies as an honest agent does, and shares the result. Unlike opposite_goal (rewards negated
// in meaning, own parameters kept), leaving a GridWorld is +1 here and every shaping step flips.
// Example: rewards (0.1, -0.1, 1) are trained on as (-0.1, 0.1, -1).
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class RewardFlipAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  void rewrite(Trajectory& traj, Rng&) const override {
    for (Transition& t : traj) t.reward = -t.reward;
  }
  Params share(const AttackInput& in) override { return in.own; }
};
}  // namespace

std::unique_ptr<Attack> make_reward_flip_attack(const AttackConfig& cfg) {
  return std::make_unique<RewardFlipAttack>(cfg);
}

}  // namespace fedrl
