// A stochastic policy pi_theta(a|s) with its parameters as one flat vector, so federation,
// attacks and defenses treat every policy alike.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "agents/environment.hpp"

namespace fedrl {

using Params = Eigen::VectorXd;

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
  std::unique_ptr<Policy> clone() const override;

 private:
  Eigen::Index row_of(const Observation& obs) const;  // obs's row in theta (checked)
  int states_;
  int actions_;
};

// Numerically stable softmax of x into out (same size); defined for non-finite inputs too.
void softmax(const double* x, int n, double* out);

}  // namespace fedrl
