// OppositeGoal attack (paper Sec. V-B): the adversary trains its own policy on its own
// environment under the opposite objective, keeps it (ignores what the server sends), and shares
// lambda * (its parameters rescaled to ||mu||).
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class OppositeGoalAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  Objective objective() const override { return Objective::kOpposite; }
  bool keeps_own() const override { return true; }
  Params share(const AttackInput& in) override { return scaled(in, in.own); }
};
}  // namespace

std::unique_ptr<Attack> make_opposite_goal_attack(const AttackConfig& cfg) {
  return std::make_unique<OppositeGoalAttack>(cfg);
}

}  // namespace fedrl
