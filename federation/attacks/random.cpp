// Random policy attack (paper Sec. V-A): theta_adv ~ N(0, sigma) elementwise from the
// adversary's own stream, rescaled to ||mu||, times lambda.
// - `random` (SPEC section 3, the default): a fresh draw every round.
// - `random_fixed` (opt-in): the paper's other reading, "the adversary maintains a set of
//   random policy parameter sampled from a Gaussian": one draw, made at the adversary's first
//   share and kept for the whole run; only its norm follows ||mu|| each round.
#include "engine/rng.hpp"
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
Params draw(const AttackInput& in, double sigma) {
  Params d(in.initial.size());
  for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = in.rng.normal(0.0, sigma);
  return d;
}

class RandomAttack final : public Attack {
 public:
  RandomAttack(AttackConfig cfg, bool fixed) : Attack(std::move(cfg)), fixed_(fixed) {}
  Params share(const AttackInput& in) override {
    const double sigma = cfg_.params.get_double("adversary.sigma");
    if (!fixed_) return scaled(in, draw(in, sigma));
    if (kept_.size() != in.initial.size()) kept_ = draw(in, sigma);
    return scaled(in, kept_);
  }

 private:
  bool fixed_;
  Params kept_;  // random_fixed: the maintained draw
};
}  // namespace

ParamSpecs random_params() {
  return {make_spec("adversary.sigma", ParamType::kDouble, 1.0, "",
                    "random: standard deviation of the draw; noise: of the noise added", 0.0,
                    std::nullopt, {}, true)};
}

std::unique_ptr<Attack> make_random_attack(const AttackConfig& cfg) {
  return std::make_unique<RandomAttack>(cfg, false);
}

std::unique_ptr<Attack> make_random_fixed_attack(const AttackConfig& cfg) {
  return std::make_unique<RandomAttack>(cfg, true);
}

}  // namespace fedrl
