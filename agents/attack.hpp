// Model-poisoning attacks (paper Sec. V, SPEC section 3). An adversary l shares
// theta_l^- = lambda * theta_adv, with theta_adv norm-matched to the honest agents' mean mu,
// which it recovers exactly from its last exchange with the server:
//   mu = (theta_l^+ - alpha theta_l^-) / (beta (m - 1)).
// Attacks are registered by the name a scenario uses (one file each: attack_*.cpp).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agents/aggregation.hpp"
#include "agents/environment.hpp"
#include "agents/policy.hpp"

namespace fedrl {

class Rng;

struct AttackConfig {
  std::string name;
  double lambda = 1.0;
  bool norm_match = true;  // rescale theta_adv to ||mu||; off: the attack's raw scale
  double sigma = 1.0;      // Random: standard deviation of the draw
};

// What the adversary knows when it shares.
struct AttackInput {
  const Params& initial;  // the federation's initial parameters
  const Params& own;      // the adversary's own (locally trained) parameters
  bool exchanged;         // false before its first reply from the server
  const Params& last_sent;
  const Params& last_received;
  SmoothingWeights last_weights;  // the weights the server used for that reply
  Rng& rng;
};

// The others' mean recovered from the last exchange; false if there is nothing to recover
// (no exchange yet, m == 1 or beta == 0).
bool recover_mean(const AttackInput& in, Params& mu);

class Attack {
 public:
  explicit Attack(AttackConfig cfg) : cfg_(std::move(cfg)) {}
  virtual ~Attack() = default;
  const AttackConfig& config() const { return cfg_; }
  // Whether the adversary trains its own policy each episode, and under which objective.
  virtual bool trains() const { return false; }
  virtual Objective objective() const { return Objective::kNormal; }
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
using AttackFactory = std::unique_ptr<Attack> (*)(const AttackConfig&);
struct AttackEntry {
  const char* name;
  AttackFactory make;
  const char* summary;
};
const std::vector<AttackEntry>& attack_registry();
std::unique_ptr<Attack> make_attack(const AttackConfig& cfg);  // null if the name is unknown
std::vector<std::string> attack_names();

}  // namespace fedrl
