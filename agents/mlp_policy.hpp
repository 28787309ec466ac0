// A multilayer perceptron policy (SPEC section 12): dense layers with ReLU or tanh hidden units,
// then a categorical head (a softmax over the output logits) for discrete actions or a Gaussian
// head (the output is the mean; state-independent log-std parameters) for continuous ones.
// FedPG-BR's CartPole net is the default config: 4-16-16-2, ReLU, tanh on the output logits.
//
// Forward pass over the layers l = 0 .. L (L = hidden.size(); layer L is the output layer):
//   a_0 = s (Observation::features, float32 values converted to double),
//   z_l = W_l a_l + b_l,  a_{l+1} = act(z_l) for l < L  (relu: max(z, 0), or tanh),
//   y = z_L, or tanh(z_L) if output_tanh.
//   Categorical: pi(.|s) = softmax(y), log pi(a|s) = y_a - log sum_b exp(y_b).
//   Gaussian: mu = y, sigma = exp(log_std) per component, log pi(a|s) =
//     sum_d [ -0.5 u_d^2 - log_std_d - 0.5 log(2 pi) ],  u_d = (a_d - mu_d) / sigma_d.
// Backward pass, for J = weight * log pi(a|s) (+ entropy_weight * H for the categorical head):
//   categorical: dJ/dy_b = weight (1{b = a} - p_b) - entropy_weight p_b (log p_b + H),
//     H = -sum_b p_b log p_b (the tabular policy's formula; terms with p_b = 0 count 0);
//   Gaussian: dJ/dmu_d = weight u_d / sigma_d, dJ/dlog_std_d = weight (u_d^2 - 1);
//   delta_L = dJ/dz_L = dJ/dy, times (1 - y^2) if output_tanh;
//   dJ/dW_l = delta_l a_l^T, dJ/db_l = delta_l,
//   delta_{l-1} = (W_l^T delta_l) .* act'(z_{l-1}),  relu' = 1{a > 0}, tanh' = 1 - a^2 (a = a_l).
//
// Layout of the flat parameter vector: layer by layer in forward order, W_l row-major (out x in)
// then b_l (out); after the output layer, for the Gaussian head only, action_dim log-std values.
// Example, 4-16-16-2: W_0 [0, 64), b_0 [64, 80), W_1 [80, 336), b_1 [336, 352), W_2 [352, 384),
// b_2 [384, 386): 386 parameters. A 3-8-1 Gaussian: W_0 [0, 24), b_0 [24, 32), W_1 [32, 40),
// b_1 [40, 41), log_std [41, 42).
//
// Initialisation (PyTorch's nn.Linear default, as FedPG-BR uses): every weight and bias of a layer
// with fan_in inputs is uniform in [-1/sqrt(fan_in), 1/sqrt(fan_in)), drawn in the flat order from
// Rng::stream(init_seed, 0, "mlp_init"); every log-std is log_std_init.
//
// Arithmetic is double and single-threaded, each sum in a fixed order (SIMD lanes included, no
// reassociation by the compiler): equal inputs give the same bits, on any number of threads. The
// const methods keep their scratch thread-local (allocated on a thread's first call, grown to the
// largest policy it meets), so they may run on several threads at once, on one policy or on
// several; the per-step ones allocate nothing once warm. The batch methods evaluate blocks of
// kBatchBlock steps with matrix-matrix products (a batched forward pass, then a batched backward
// pass): the per-step values up to rounding (their sums run in another order), not the same bits.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "agents/policy.hpp"

namespace fedrl {

enum class MlpActivation { kRelu, kTanh };

// "relu" or "tanh"; throws std::invalid_argument naming the value otherwise.
MlpActivation parse_mlp_activation(std::string_view name);
const char* to_string(MlpActivation a);

struct MlpConfig {
  int obs_dim = 4;                     // size of Observation::features
  std::vector<int> hidden = {16, 16};  // units per hidden layer; empty: a linear policy
  MlpActivation activation = MlpActivation::kRelu;  // of every hidden layer
  bool output_tanh = true;  // tanh on the output layer (the logits, or the Gaussian mean)
  // Exactly one of the two is nonzero: discrete actions (a categorical head) or the dimension of
  // a continuous action (a Gaussian head).
  int actions = 2;
  int action_dim = 0;
  double log_std_init = 0.0;    // Gaussian: the initial value of every log-std parameter
  std::uint64_t init_seed = 1;  // initialisation from Rng::stream(init_seed, 0, "mlp_init")
};

class MlpPolicy final : public Policy {
 public:
  // Steps per block of the batch methods (the inner dimension of their weight-gradient products;
  // their scratch holds a block's activations and deltas).
  static constexpr int kBatchBlock = 128;

  // Throws std::invalid_argument for a config it cannot build (sizes < 1, not exactly one head).
  explicit MlpPolicy(MlpConfig cfg);
  std::string name() const override { return "mlp"; }
  const MlpConfig& config() const { return cfg_; }
  bool continuous() const { return cfg_.action_dim > 0; }
  int num_actions() const { return cfg_.actions; }  // 0 for the Gaussian head
  int action_dim() const override { return cfg_.action_dim; }
  // Sets the parameters to the deterministic initialisation of config().init_seed.
  void initialize();
  // Multiply-accumulate count of one forward pass (sum over layers of out * in).
  long forward_macs() const;
  // Offsets into the flat vector: layer l's weights and biases (l = hidden.size() is the output
  // layer) and the first log-std (Gaussian head; num_params() otherwise).
  Eigen::Index weight_offset(int layer) const { return layers_[layer].w_off; }
  Eigen::Index bias_offset(int layer) const { return layers_[layer].b_off; }
  Eigen::Index log_std_offset() const { return log_std_off_; }

  // --- Categorical head (num_actions() > 0) ---
  void probabilities(const Observation& obs, Eigen::VectorXd& out) const override;
  // log pi(action|obs), from the logits (log-softmax; defined as log of probabilities() when a
  // logit is not finite).
  double log_prob(const Observation& obs, int action) const;
  // The most probable action (ties: the lowest index), as run_episode's greedy choice.
  int greedy_action(const Observation& obs) const;
  // An action drawn with rng.categorical(probabilities), or greedy_action() (no draw) if greedy.
  int sample_action(const Observation& obs, Rng& rng, bool greedy) const;
  void accumulate_gradient(const Observation& obs, int action, double weight, double entropy_weight,
                           Params& grad) const override;
  // `probs`: probabilities(obs) under the current parameters (run_episode records them); used
  // instead of the softmax, the hidden layers still run. The same bits as accumulate_gradient.
  void accumulate_gradient_from(const double* probs, const Observation& obs, int action,
                                double weight, double entropy_weight, Params& grad) const override;

  // --- Gaussian head (action_dim() > 0) ---
  // (Non-finite parameters get no special rule here: IEEE arithmetic carries them through.)
  // The mean action mu(obs) into mu[0 .. action_dim()).
  void mean_action(const Observation& obs, double* mu) const;
  // a_d = mu_d + exp(log_std_d) * rng.normal(), d = 0, 1, ... in order; greedy: a = mu, no draw.
  void sample_continuous(const Observation& obs, Rng& rng, bool greedy, double* a) const override;
  double log_prob_continuous(const Observation& obs, const double* a) const override;
  // Adds d/dtheta [weight * log pi(a|obs)] (every weight, bias and log-std) to grad.
  void accumulate_gradient_continuous(const Observation& obs, const double* a, double weight,
                                      Params& grad) const override;

  // --- Batch methods: R steps at once ---
  // obs: R x obs_dim float32 values, row-major (step r's features at obs + r * obs_dim);
  // actions: R ints (categorical) or R x action_dim doubles, row-major (Gaussian); weights: R.
  // `theta` is the parameter vector pi is evaluated at (num_params() values, this policy's layout;
  // the overloads without it use params()), so log-probabilities or gradients under another
  // vector (FedPG-BR's theta_0) need no second policy. R = 0 is allowed and does nothing.
  //
  // out[r] = log pi_theta(actions[r] | obs_r).
  void batch_log_probs(const Params& theta, const float* obs, const int* actions, Eigen::Index rows,
                       double* out) const;
  void batch_log_probs(const float* obs, const int* actions, Eigen::Index rows, double* out) const {
    batch_log_probs(theta_, obs, actions, rows, out);
  }
  void batch_log_probs_continuous(const Params& theta, const float* obs, const double* actions,
                                  Eigen::Index rows, double* out) const;
  void batch_log_probs_continuous(const float* obs, const double* actions, Eigen::Index rows,
                                  double* out) const {
    batch_log_probs_continuous(theta_, obs, actions, rows, out);
  }
  // grad += sum_r d/dtheta [weights[r] log pi_theta(actions[r]|obs_r) + entropy_weight H_r]:
  // the sum of accumulate_gradient over the rows, up to rounding (GPOMDP over a batch of
  // episodes: weights[r] = w_t / B).
  void accumulate_batch_gradient(const Params& theta, const float* obs, const int* actions,
                                 const double* weights, Eigen::Index rows, double entropy_weight,
                                 Params& grad) const;
  void accumulate_batch_gradient(const float* obs, const int* actions, const double* weights,
                                 Eigen::Index rows, double entropy_weight, Params& grad) const {
    accumulate_batch_gradient(theta_, obs, actions, weights, rows, entropy_weight, grad);
  }
  // grad += sum_r d/dtheta [weights[r] log pi_theta(actions_r|obs_r)]: the sum of
  // accumulate_gradient_continuous over the rows, up to rounding.
  void accumulate_batch_gradient_continuous(const Params& theta, const float* obs,
                                            const double* actions, const double* weights,
                                            Eigen::Index rows, Params& grad) const;
  void accumulate_batch_gradient_continuous(const float* obs, const double* actions,
                                            const double* weights, Eigen::Index rows,
                                            Params& grad) const {
    accumulate_batch_gradient_continuous(theta_, obs, actions, weights, rows, grad);
  }

  // The trajectory's gradient through the batch methods (its steps as rows): the per-step sum up
  // to rounding, at about half its cost.
  void accumulate_trajectory_gradient(const Trajectory& traj, const double* weights,
                                      double entropy_weight, const std::vector<double>* probs,
                                      Params& grad) const override;

  std::unique_ptr<Policy> clone() const override;

 private:
  struct Layer {
    int in, out;
    Eigen::Index w_off, b_off;
  };
  // Per-step scratch, in doubles: the activations a_0 .. a_L and y (act_off_[l] is a_l's offset,
  // act_off_[L + 1] y's; sum_width_ in all), then p (out_dim_), then two delta vectors of
  // max_width_ (the first holds delta_L when backward() starts).
  std::size_t step_scratch_size() const;
  // Forward pass of one observation into the scratch s (activations and output y).
  void forward(const Observation& obs, double* s) const;
  // Adds dJ/dtheta to grad, given the forward pass and delta_L in the scratch s.
  void backward(double* s, Params& grad) const;
  // The batch methods on one block of rows (at most kBatchBlock).
  void batch_forward(const double* theta, const float* obs, Eigen::Index rows, double* s) const;
  void batch_backward(const double* theta, Eigen::Index rows, double* s, double* grad) const;
  Eigen::Index batch_scratch_size() const;

  MlpConfig cfg_;
  std::vector<Layer> layers_;
  std::vector<Eigen::Index> act_off_;  // per-step scratch offsets (see step_scratch_size)
  Eigen::Index log_std_off_ = 0;
  int out_dim_ = 0;    // actions or action_dim
  int max_width_ = 0;  // the widest of obs_dim, the hidden layers and the output
  int sum_width_ = 0;  // obs_dim + sum(hidden) + out_dim_
};

}  // namespace fedrl
