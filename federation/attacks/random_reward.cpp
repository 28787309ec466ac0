// `random_reward` (FedPG-BR's appendix attacker, SPEC 12): trains on its experience with the
// rewards of each episode shuffled among its steps (a uniform random permutation from the
// adversary's own stream, Fisher-Yates from the last step) before its update or gradient is
// computed, and shares the result as if honest.
// Example: rewards (1, 2, 3): one of the 6 orders, each with probability 1/6; their sum stays 6.
#include "engine/rng.hpp"
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class RandomRewardAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  void rewrite(Trajectory& traj, Rng& rng) const override {
    for (std::size_t i = traj.size(); i > 1; --i)
      std::swap(traj[i - 1].reward, traj[rng.uniform_int(i)].reward);
  }
  Params share(const AttackInput& in) override { return in.own; }
};
}  // namespace

std::unique_ptr<Attack> make_random_reward_attack(const AttackConfig& cfg) {
  return std::make_unique<RandomRewardAttack>(cfg);
}

}  // namespace fedrl
