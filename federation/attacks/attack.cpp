#include "federation/attacks/attack.hpp"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>

#include "engine/check.hpp"

namespace fedrl {

std::unique_ptr<Attack> make_random_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_random_fixed_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_opposite_goal_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_adaming_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_ipm_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_alie_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_min_max_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_min_sum_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_sign_flip_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_noise_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_random_action_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_reward_flip_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_range_noise_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_fixed_action_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_zero_gradient_attack(const AttackConfig& cfg);
std::unique_ptr<Attack> make_random_reward_attack(const AttackConfig& cfg);
ParamSpecs random_params();
ParamSpecs alie_params();

bool recover_mean(const AttackInput& in, Params& mu) {
  const SmoothingWeights& w = in.last_weights;
  if (!in.exchanged && in.estimate_own) {
    mu = in.own;
    return true;
  }
  if (!in.exchanged || w.m < 2 || w.beta <= 0.0) return false;
  mu = (in.last_received - w.alpha * in.last_sent) / (w.beta * (w.m - 1));
  return true;
}

HonestView honest_view(std::vector<const Params*> updates) {
  HonestView h;
  h.updates = std::move(updates);
  FEDRL_CHECK(!h.updates.empty());
  const double c = static_cast<double>(h.updates.size());
  h.mean = *h.updates.front();
  for (std::size_t j = 1; j < h.updates.size(); ++j) h.mean += *h.updates[j];
  h.mean /= c;
  h.std = Params::Zero(h.mean.size());
  if (h.updates.size() > 1) {
    for (const Params* x : h.updates) h.std += (*x - h.mean).cwiseAbs2();
    h.std = (h.std / (c - 1)).cwiseSqrt();
  }
  return h;
}

Params Attack::scaled(const AttackInput& in, const Params& direction) const {
  if (!cfg_.norm_match) return cfg_.lambda * direction;
  Params mu;
  const double dnorm = direction.norm();
  if (!recover_mean(in, mu) || dnorm == 0.0) return in.initial;
  return (cfg_.lambda * mu.norm() / dnorm) * direction;
}

Params inner_product_manipulation(const AttackInput& in, double lambda) {
  if (in.honest != nullptr) return -lambda * in.honest->mean;
  Params mu;
  if (!recover_mean(in, mu)) return in.initial;
  return -lambda * mu;
}

double alie_z_max(int n, int f) {
  FEDRL_CHECK(n >= 1);
  const int s = n / 2 + 1 - f;  // floor(n/2 + 1) - f
  if (s <= 0) return std::numeric_limits<double>::infinity();
  const double p = static_cast<double>(n - s) / n;
  return boost::math::quantile(boost::math::normal(), p);
}

Params std_perturbation(const HonestView& h) {
  const double norm = h.std.norm();
  if (norm == 0.0) return Params::Zero(h.std.size());
  return -h.std / norm;
}

namespace {
class PerturbedMeanAttack final : public Attack {
 public:
  PerturbedMeanAttack(AttackConfig cfg, HonestMeasure measure)
      : Attack(std::move(cfg)), measure_(measure) {}
  KnowledgeUse knowledge_use() const override { return KnowledgeUse::kOmniscient; }
  Params share(const AttackInput& in) override {
    if (in.honest == nullptr) return in.initial;
    const HonestView& h = *in.honest;
    double bound = 0.0;
    for (const Params* x : h.updates) bound = std::max(bound, measure_(*x, h));
    const Params p = std_perturbation(h);
    return h.mean +
           largest_gamma([&](double g) { return measure_(h.mean + g * p, h) <= bound; }) * p;
  }

 private:
  HonestMeasure measure_;
};
}  // namespace

std::unique_ptr<Attack> make_perturbed_mean_attack(const AttackConfig& cfg, HonestMeasure measure) {
  return std::make_unique<PerturbedMeanAttack>(cfg, measure);
}

namespace {
// The compiled-in components, then those added at run time (add_attack).
Registry<Attack, AttackConfig>& attack_table() {
  static Registry<Attack, AttackConfig> table = {
      {"random", make_random_attack, "a fresh N(0, sigma) draw each round, norm-matched",
       random_params},
      {"random_fixed", make_random_fixed_attack,
       "one N(0, sigma) draw kept for the whole run (paper: 'maintains'), norm-matched",
       random_params},
      {"opposite_goal", make_opposite_goal_attack,
       "trains on its own environment with the reward negated in meaning, norm-matched"},
      {"adaming", make_adaming_attack, "-lambda * (recovered mean of the others): AdAMInG"},
      {"ipm", make_ipm_attack,
       "inner-product manipulation: -lambda * the honest mean (own: recovered, as AdAMInG)"},
      {"alie", make_alie_attack,
       "a little is enough: mu_t - z sigma_t, coordinate-wise (needs omniscient)", alie_params},
      {"min_max", make_min_max_attack,
       "mu_t + gamma p (p = -sigma_t normalised), the largest gamma leaving it no farther from "
       "any honest update than the honest spread (needs omniscient)"},
      {"min_sum", make_min_sum_attack,
       "mu_t + gamma p (p = -sigma_t normalised), the largest gamma leaving its squared "
       "distances to the honest updates no larger than an honest one's (needs omniscient)"},
      {"sign_flip", make_sign_flip_attack,
       "trains honestly, sends its own update reversed and scaled by lambda"},
      {"noise", make_noise_attack, "trains honestly, sends its parameters + N(0, sigma^2)",
       random_params},  // random's adversary.sigma
      {"random_action", make_random_action_attack,
       "acts uniformly at random, trains on that experience, shares it as if honest"},
      {"reward_flip", make_reward_flip_attack, "trains on -r and shares the result"},
      {"range_noise", make_range_noise_attack,
       "trains honestly, sends its update + U(-1, 1) * 3 * (max - min) per parameter tensor "
       "(FedPG-BR's random noise)"},
      {"fixed_action", make_fixed_action_attack,
       "always takes action 0 (continuous: zero), trains on that experience, shares it as if "
       "honest (FedPG-BR's random action)"},
      {"zero_gradient", make_zero_gradient_attack, "sends the zero vector"},
      {"random_reward", make_random_reward_attack,
       "trains with each episode's rewards shuffled among its steps and shares the result"},
  };
  return table;
}
}  // namespace

const std::vector<AttackEntry>& attack_registry() { return attack_table().entries(); }

void add_attack(AttackEntry e) { attack_table().add(std::move(e)); }

const ParamSet& attack_defaults() {
  static const ParamSet defaults = defaults_of(registered_params(attack_registry()));
  return defaults;
}

std::unique_ptr<Attack> make_attack(const AttackConfig& cfg) {
  return make_registered(attack_registry(), cfg.name, cfg);
}

std::vector<std::string> attack_names() { return registered_names(attack_registry()); }

}  // namespace fedrl
