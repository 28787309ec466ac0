// `noise` (SPEC 10): trains honestly (from the server's replies) and sends
// theta_l^- = theta_local + N(0, sigma^2) per coordinate (sigma = adversary.sigma), drawn from
// the adversary's own stream, fresh every round.
// Example: sigma = 0.5 over 20000 coordinates: the added noise has mean ~0 and std ~0.5.
#include "engine/rng.hpp"
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class NoiseAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  Params share(const AttackInput& in) override {
    Params out = in.own;
    const double sigma = cfg_.params.get_double("adversary.sigma");
    for (Eigen::Index i = 0; i < out.size(); ++i) out[i] += in.rng.normal(0.0, sigma);
    return out;
  }
};
}  // namespace

std::unique_ptr<Attack> make_noise_attack(const AttackConfig& cfg) {
  return std::make_unique<NoiseAttack>(cfg);
}

}  // namespace fedrl
