// Random policy attack (paper Sec. V-A): theta_adv ~ N(0, sigma) elementwise, drawn afresh
// every round from the adversary's own stream, rescaled to ||mu||, times lambda.
#include "agents/attack.hpp"
#include "engine/rng.hpp"

namespace fedrl {
namespace {
class RandomAttack final : public Attack {
 public:
  using Attack::Attack;
  Params share(const AttackInput& in) override {
    Params d(in.initial.size());
    for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = in.rng.normal(0.0, cfg_.sigma);
    return scaled(in, d);
  }
};
}  // namespace

std::unique_ptr<Attack> make_random_attack(const AttackConfig& cfg) {
  return std::make_unique<RandomAttack>(cfg);
}

}  // namespace fedrl
