// Model-poisoning attacks (paper Sec. V, SPEC sections 3 and 10). An adversary l shares
// theta_l^- in place of its honest parameters. The paper's attacks share lambda * theta_adv, with
// theta_adv norm-matched to the honest agents' mean mu, which the adversary recovers exactly from
// its last exchange with the server ("own" knowledge):
//   mu = (theta_l^+ - alpha theta_l^-) / (beta (m - 1)).
// (Under a robust aggregator this recovers the aggregate R_l the server mixed into its reply.)
// "Omniscient" knowledge (SPEC 10): the adversary sees the honest updates of the current round
// (HonestView); the federation computes its share when the round closes (federation.hpp).
// Attacks are registered by the name a scenario uses (one file each: attacks/<name>.cpp).
// Under a gradient strategy (fedpg, fedpg_br; SPEC 12) agents send gradient estimates, and the
// federation gives an attack `own` = the adversary's own honest gradient estimate of the round,
// `initial` = 0, no exchange yet and estimate_own: each formula then reads in gradient space
// (sign_flip sends -lambda g, adaming and ipm -lambda g, noise g + N(0, sigma^2), random a draw
// scaled to lambda ||g||; alie, min_max, min_sum act on the round's honest gradients).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agents/learner.hpp"
#include "agents/policy.hpp"
#include "engine/registry.hpp"
#include "envs/environment.hpp"
#include "federation/aggregation.hpp"

namespace fedrl {

class Rng;

// Every attack's own keys at their defaults (an attack reads its keys from AttackConfig::params).
const ParamSet& attack_defaults();

struct AttackConfig {
  std::string name;
  double lambda = 1.0;
  bool norm_match = true;         // rescale theta_adv to ||mu||; off: the attack's raw scale
  std::string knowledge = "own";  // "own" | "omniscient"
  int n_agents = 0;               // the federation's n (alie's z_max)
  int n_adversaries = 1;          // the number of adversaries, f (alie's z_max)
  // The scenario's values, where an attack reads the keys it declares (its registry entry's
  // `params`: e.g. random's adversary.sigma, alie's adversary.alie_z).
  ParamSet params = attack_defaults();
};

// Omniscient knowledge: the honest updates of the current round, their coordinate-wise mean
// mu_t and sample standard deviation sigma_t (1/(c - 1); zero for one update).
struct HonestView {
  std::vector<const Params*> updates;  // in agent order
  Params mean, std;
};
HonestView honest_view(std::vector<const Params*> updates);

// What the adversary knows when it shares.
struct AttackInput {
  const Params& initial;  // the federation's initial parameters
  const Params& own;      // the adversary's own (locally trained) parameters
  bool exchanged;         // false before its first reply from the server
  const Params& last_sent;
  const Params& last_received;
  SmoothingWeights last_weights;       // the weights the server used for that reply
  Rng& rng;                            // the adversary's own stream
  const HonestView* honest = nullptr;  // omniscient knowledge; null under own
  // Before its first exchange, estimate the others' mean by `own` (adversary.before_exchange =
  // "own"; the adversary then trains honestly until it has one).
  bool estimate_own = false;
  // Where each of the policy's parameter tensors starts in the flat vector (a layer's weights,
  // its biases, ...; Policy::tensor_starts), for attacks that act per tensor.
  const std::vector<Eigen::Index>* tensors = nullptr;
};

// The others' mean recovered from the last exchange; false if there is nothing to recover
// (no exchange yet, m == 1 or beta == 0). With estimate_own and no exchange yet: `own`.
bool recover_mean(const AttackInput& in, Params& mu);

// Which values of adversary.knowledge an attack accepts.
enum class KnowledgeUse { kOwn, kOmniscient, kEither };

class Attack {
 public:
  explicit Attack(AttackConfig cfg) : cfg_(std::move(cfg)) {}
  virtual ~Attack() = default;
  const AttackConfig& config() const { return cfg_; }
  bool omniscient() const { return cfg_.knowledge == "omniscient"; }
  virtual KnowledgeUse knowledge_use() const { return KnowledgeUse::kOwn; }
  // Refuses (ParamSet::fail on config().params) a configuration of its own keys it cannot run.
  virtual void check() const {}
  // Whether the adversary trains its own policy each episode, and under which objective.
  virtual bool trains() const { return false; }
  virtual Objective objective() const { return Objective::kNormal; }
  // Whether it ignores the server's replies and keeps training its own parameters.
  virtual bool keeps_own() const { return false; }
  // The policy it acts with while training (null: its own).
  virtual const Policy* actor(const Environment&) { return nullptr; }
  // Rewrites the experience it trains on (e.g. the rewards).
  virtual void rewrite(Trajectory&, Rng&) const {}
  // theta_l^- for this round.
  virtual Params share(const AttackInput& in) = 0;

 protected:
  // lambda * direction rescaled to ||mu|| (if norm matching and mu is known; else to the
  // direction's own norm when norm matching is off; the initial parameters if mu is unknown).
  Params scaled(const AttackInput& in, const Params& direction) const;
  AttackConfig cfg_;
};

// The registry: every attack by the name a scenario uses (the table is in attack.cpp; each
// attack_<name>.cpp defines its factory).
using AttackEntry = RegistryEntry<Attack, AttackConfig>;
const std::vector<AttackEntry>& attack_registry();
// Adds a component defined at run time (a built-in name is refused: engine/registry.hpp).
void add_attack(AttackEntry e);
std::unique_ptr<Attack> make_attack(const AttackConfig& cfg);  // null if the name is unknown
std::vector<std::string> attack_names();

// Pieces several attacks share.
// -lambda * mu (ipm, adaming): mu the honest mean of the round (omniscient) or recovered from the
// last exchange (own); the initial parameters if there is nothing to know yet.
Params inner_product_manipulation(const AttackInput& in, double lambda);
// ALIE's z_max = Phi^-1((n - s)/n), s = floor(n/2 + 1) - f; +infinity if s <= 0.
double alie_z_max(int n, int f);
// Min-Max / Min-Sum: the largest gamma in a bisection of 30 halvings from gamma = 10 with
// ok(gamma) true (0 if none); its resolution is 10 / 2^29.
constexpr double kGammaStart = 10.0;
constexpr int kGammaSteps = 30;
template <class Ok>
double largest_gamma(Ok&& ok) {
  double gamma = kGammaStart, step = kGammaStart, found = 0.0;
  for (int t = 0; t < kGammaSteps; ++t) {
    if (ok(gamma)) {
      found = gamma;
      gamma += step / 2;
    } else {
      gamma -= step / 2;
    }
    step /= 2;
  }
  return found;
}
// The unit perturbation p = -sigma_t / ||sigma_t|| (zero if sigma_t = 0).
Params std_perturbation(const HonestView& h);
// Min-Max / Min-Sum: an omniscient attack sharing mu_t + gamma p, gamma = largest_gamma(
// measure(mu_t + gamma p) <= bound), where measure(x, h) says how far x is from the honest updates
// and bound is the largest measure an honest update has; the initial parameters with no honest
// update in the round.
using HonestMeasure = double (*)(const Params& x, const HonestView& h);
std::unique_ptr<Attack> make_perturbed_mean_attack(const AttackConfig& cfg, HonestMeasure measure);

}  // namespace fedrl
