// `fixed_action` (what FedPG-BR's code does under "random action", SPEC 12): in its environment
// the adversary always takes action 0 (a continuous task: the zero action, e.g. no torque), trains
// its own policy on that experience with the usual update and shares the result as if honest
// (under a gradient strategy: its gradient estimate of that experience).
// Example: CartPole: every step pushes left; the episode ends when the pole falls (about 10 steps).
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
// A policy with no parameters that always picks action 0, or the zero vector of a continuous
// action space.
class FixedPolicy final : public Policy {
 public:
  explicit FixedPolicy(const Environment& env)
      : actions_(env.num_actions()), dim_(env.action_dim()) {}
  std::string name() const override { return "fixed"; }
  void probabilities(const Observation&, Eigen::VectorXd& out) const override {
    out = Eigen::VectorXd::Zero(actions_);
    out[0] = 1.0;
  }
  void accumulate_gradient(const Observation&, int, double, double, Params&) const override {}
  int action_dim() const override { return dim_; }
  void sample_continuous(const Observation&, Rng&, bool, double* a) const override {
    for (int d = 0; d < dim_; ++d) a[d] = 0.0;
  }
  std::unique_ptr<Policy> clone() const override { return std::make_unique<FixedPolicy>(*this); }

 private:
  int actions_, dim_;
};

class FixedActionAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  const Policy* actor(const Environment& env) override {
    if (!fixed_) fixed_ = std::make_unique<FixedPolicy>(env);
    return fixed_.get();
  }
  Params share(const AttackInput& in) override { return in.own; }

 private:
  std::unique_ptr<Policy> fixed_;
};
}  // namespace

std::unique_ptr<Attack> make_fixed_action_attack(const AttackConfig& cfg) {
  return std::make_unique<FixedActionAttack>(cfg);
}

}  // namespace fedrl
