#include "agents/attack.hpp"

namespace fedrl {

std::unique_ptr<Attack> make_random_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_random_fixed_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_opposite_goal_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_adaming_attack(const AttackConfig& cfg);

bool recover_mean(const AttackInput& in, Params& mu) {
  const SmoothingWeights& w = in.last_weights;
  if (!in.exchanged || w.m < 2 || w.beta <= 0.0) return false;
  mu = (in.last_received - w.alpha * in.last_sent) / (w.beta * (w.m - 1));
  return true;
}

Params Attack::scaled(const AttackInput& in, const Params& direction) const {
  if (!cfg_.norm_match) return cfg_.lambda * direction;
  Params mu;
  const double dnorm = direction.norm();
  if (!recover_mean(in, mu) || dnorm == 0.0) return in.initial;
  return (cfg_.lambda * mu.norm() / dnorm) * direction;
}

const std::vector<AttackEntry>& attack_registry() {
  static const std::vector<AttackEntry> table = {
      {"random", make_random_attack, "a fresh N(0, sigma) draw each round, norm-matched"},
      {"random_fixed", make_random_fixed_attack,
       "one N(0, sigma) draw kept for the whole run (paper: 'maintains'), norm-matched"},
      {"opposite_goal", make_opposite_goal_attack,
       "trains on its own environment with the reward negated in meaning, norm-matched"},
      {"adaming", make_adaming_attack, "-lambda * (recovered mean of the others): AdAMInG"},
  };
  return table;
}

std::unique_ptr<Attack> make_attack(const AttackConfig& cfg) {
  for (const auto& e : attack_registry())
    if (cfg.name == e.name) return e.make(cfg);
  return nullptr;
}

std::vector<std::string> attack_names() {
  std::vector<std::string> out;
  for (const auto& e : attack_registry()) out.push_back(e.name);
  return out;
}

}  // namespace fedrl
