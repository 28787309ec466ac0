// A stochastic policy pi_theta(a|s) with its parameters as one flat vector, so federation,
// attacks and defenses treat every policy alike.
//   Discrete actions: probabilities() and accumulate_gradient() (the tabular softmax, the CNN,
//   the MLP with a categorical head).
//   Continuous actions (action_dim() > 0): sample_continuous(), log_prob_continuous() and
//   accumulate_gradient_continuous() (the MLP with a Gaussian head).
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "envs/environment.hpp"

namespace fedrl {

class Rng;
using Params = Eigen::VectorXd;

// The largest continuous action fedrl's tasks take (Pendulum: 1).
inline constexpr int kMaxActionDim = 4;

// One step of an episode: the observation acted on, the action and the reward it brought.
struct Transition {
  Observation obs;
  int action;  // discrete: the action taken; continuous: -1
  double reward;
  std::array<double, kMaxActionDim> value{};  // continuous: the action's components
};
using Trajectory = std::vector<Transition>;

class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  Params& params() { return theta_; }
  const Params& params() const { return theta_; }
  Eigen::Index num_params() const { return theta_.size(); }

  // Action probabilities for an observation (size num_actions).
  virtual void probabilities(const Observation& obs, Eigen::VectorXd& out) const = 0;
  // Adds d/dtheta [ weight * log pi(action|obs) + entropy_weight * H(pi(.|obs)) ] to grad.
  virtual void accumulate_gradient(const Observation& obs, int action, double weight,
                                   double entropy_weight, Params& grad) const = 0;
  // The same, given `probs`: what probabilities(obs, .) gives with the parameters as they are
  // now (an episode's acting pass records them). A policy that can use them does not compute
  // them again; the result has the same bits either way.
  virtual void accumulate_gradient_from(const double* probs, const Observation& obs, int action,
                                        double weight, double entropy_weight, Params& grad) const {
    (void)probs;
    accumulate_gradient(obs, action, weight, entropy_weight, grad);
  }

  // Continuous: the action's dimension (0: a discrete policy).
  virtual int action_dim() const { return 0; }
  // Continuous: an action drawn from pi(.|obs) with rng, or its mean if greedy (no draw), into
  // a[0 .. action_dim()).
  virtual void sample_continuous(const Observation& obs, Rng& rng, bool greedy, double* a) const;
  // Continuous: log pi(a|obs).
  virtual double log_prob_continuous(const Observation& obs, const double* a) const;
  // Continuous: adds d/dtheta [ weight * log pi(a|obs) ] to grad.
  virtual void accumulate_gradient_continuous(const Observation& obs, const double* a,
                                              double weight, Params& grad) const;

  // What the run reports about the honest agents' final policies of this kind (`ps`, against the
  // initial parameters), beyond returns: nullopt where the kind has nothing (the tabular policy:
  // how much they disagree, policy_disagreement below).
  struct Population {
    double disagreement = 0;
    int visited_states = 0;
  };
  virtual std::optional<Population> population(const std::vector<const Params*>& /*ps*/,
                                               const Params& /*initial*/) const {
    return std::nullopt;
  }

  // Adds sum_t weights[t] d/dtheta log pi(a_t|s_t) (+ entropy_weight dH_t, discrete policies)
  // over the steps of `traj` to grad: the REINFORCE / GPOMDP sum. `probs`, if not null, holds
  // each step's action probabilities as accumulate_gradient_from takes them. The default calls
  // accumulate_gradient_from, accumulate_gradient or accumulate_gradient_continuous per step, in
  // order; a policy may do the whole trajectory at once (the MLP's batch kernels).
  virtual void accumulate_trajectory_gradient(const Trajectory& traj, const double* weights,
                                              double entropy_weight,
                                              const std::vector<double>* probs, Params& grad) const;

  virtual std::unique_ptr<Policy> clone() const = 0;

 protected:
  Params theta_;
};

// pi(a|s) = softmax(theta[s, :]); theta is |S| x |A|, row-major in the flat vector.
class TabularSoftmaxPolicy final : public Policy {
 public:
  TabularSoftmaxPolicy(int num_states, int num_actions);
  std::string name() const override { return "tabular_softmax"; }
  int num_states() const { return states_; }
  int num_actions() const { return actions_; }
  void probabilities(const Observation& obs, Eigen::VectorXd& out) const override;
  void accumulate_gradient(const Observation& obs, int action, double weight, double entropy_weight,
                           Params& grad) const override;
  void accumulate_gradient_from(const double* probs, const Observation& obs, int action,
                                double weight, double entropy_weight, Params& grad) const override;
  std::optional<Population> population(const std::vector<const Params*>& ps,
                                       const Params& initial) const override;
  std::unique_ptr<Policy> clone() const override;

 private:
  Eigen::Index row_of(const Observation& obs) const;  // obs's row in theta (checked)
  int states_;
  int actions_;
};

// How much tabular softmax policies disagree (parameters |S| x |A|, row-major, `actions` per row).
// Over the visited states, those whose row some policy holds changed from `initial` (where every
// policy still holds the initial row they agree trivially: untrained, or trained and then
// aggregated back, e.g. by a median), the mean over states of the mean over pairs of policies of
// the total-variation distance TV(p, q) = 1/2 sum_a |p_a - q_a|, in [0, 1] (0: the policies act
// alike). A constant added to a row changes nothing (softmax ignores it). Empty with fewer than
// 2 policies or no visited state. E.g. initial rows (0, 0); policy A rows (0, 0), (ln 3, 0),
// (1, 1); policy B rows (0, 0), (0, 0), (2, 2): state 0 is unvisited, state 1 gives
// TV((0.75, 0.25), (0.5, 0.5)) = 0.25, state 2 gives 0: disagreement 0.125 over 2 states.
struct PolicyDisagreement {
  double mean_tv = 0;
  int visited_states = 0;
};
std::optional<PolicyDisagreement> policy_disagreement(const std::vector<const Params*>& ps,
                                                      const Params& initial, int actions);

// Numerically stable softmax of x into out (same size); defined for non-finite inputs too.
void softmax(const double* x, int n, double* out);

}  // namespace fedrl
