// `random_action` (FedPG-BR's random-action attacker, SPEC 10): in its environment it acts
// uniformly at random (from its episode stream), trains its own policy on that experience with
// the usual REINFORCE update (from the server's replies, as an honest agent does) and shares the
// result as if honest.
// Example: 4 actions: every action has probability 1/4 in every state, whatever theta is. A
// continuous task (Pendulum): each component uniform in its bounds ([-2, 2]).
#include "engine/rng.hpp"
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
// A policy with no parameters that picks every action with probability 1 / num_actions, or each
// component of a continuous action uniformly in the environment's bounds.
class UniformPolicy final : public Policy {
 public:
  explicit UniformPolicy(const Environment& env) : actions_(env.num_actions()) {
    for (int d = 0; d < env.action_dim(); ++d) {
      low_.push_back(env.action_low(d));
      high_.push_back(env.action_high(d));
    }
  }
  std::string name() const override { return "uniform"; }
  void probabilities(const Observation&, Eigen::VectorXd& out) const override {
    out = Eigen::VectorXd::Constant(actions_, 1.0 / actions_);
  }
  void accumulate_gradient(const Observation&, int, double, double, Params&) const override {}
  int action_dim() const override { return static_cast<int>(low_.size()); }
  void sample_continuous(const Observation&, Rng& rng, bool, double* a) const override {
    for (std::size_t d = 0; d < low_.size(); ++d) a[d] = rng.uniform(low_[d], high_[d]);
  }
  std::unique_ptr<Policy> clone() const override { return std::make_unique<UniformPolicy>(*this); }

 private:
  int actions_;
  std::vector<double> low_, high_;  // continuous: the bounds of each component
};

class RandomActionAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  const Policy* actor(const Environment& env) override {
    if (!uniform_) uniform_ = std::make_unique<UniformPolicy>(env);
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
