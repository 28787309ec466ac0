// `random_action` (FedPG-BR's random-action attacker, SPEC 10): in its environment it acts
// uniformly at random (from its episode stream), trains its own policy on that experience with
// the usual REINFORCE update (from the server's replies, as an honest agent does) and shares the
// result as if honest.
// Example: 4 actions: every action has probability 1/4 in every state, whatever theta is.
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
// A policy with no parameters that picks every action with probability 1 / num_actions.
class UniformPolicy final : public Policy {
 public:
  explicit UniformPolicy(int num_actions) : actions_(num_actions) {}
  std::string name() const override { return "uniform"; }
  void probabilities(const Observation&, Eigen::VectorXd& out) const override {
    out = Eigen::VectorXd::Constant(actions_, 1.0 / actions_);
  }
  void accumulate_gradient(const Observation&, int, double, double, Params&) const override {}
  std::unique_ptr<Policy> clone() const override { return std::make_unique<UniformPolicy>(*this); }

 private:
  int actions_;
};

class RandomActionAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  const Policy* actor(const Environment& env) override {
    if (!uniform_) uniform_ = std::make_unique<UniformPolicy>(env.num_actions());
    return uniform_.get();
  }
  Params share(const AttackInput& in) override { return in.own; }

 private:
  std::unique_ptr<Policy> uniform_;
};
}  // namespace

std::unique_ptr<Attack> make_random_action_attack(const AttackConfig& cfg) {
  return std::make_unique<RandomActionAttack>(cfg);
}

}  // namespace fedrl
