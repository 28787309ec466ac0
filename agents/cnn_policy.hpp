// A small convolutional policy in the spirit of the paper's C3F2 (SPEC section 6): conv layers
// with ReLU (each optionally followed by a 2x2 max-pool), one dense hidden layer with ReLU and a
// dense output layer with a softmax over the actions. Every weight and bias lives in the one
// flat Params vector, so federation, attacks and defenses treat it like any other policy.
//
// Layout of the flat vector, layer by layer in forward order: the weights, row-major
// (out x in; for a conv layer, in = in_channels * k * k ordered (channel, ky, kx)), then the
// biases. Observations are Observation::features, row-major channels x height x width.
// Arithmetic is double, single-threaded, so results are bit-identical for equal inputs.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "agents/policy.hpp"

namespace fedrl {

struct ConvLayerSpec {
  int channels = 8;  // output channels
  int kernel = 3;    // square, odd; padding kernel / 2 ("same" at stride 1)
  int stride = 1;
  bool pool = false;  // 2x2 max-pool (stride 2, floor) after the ReLU
};

struct CnnConfig {
  int in_channels = 1, in_height = 18, in_width = 32;
  std::vector<ConvLayerSpec> conv = {{4, 5, 2, false}, {8, 3, 1, true}, {8, 3, 1, true}};
  int hidden = 32;  // units of the dense hidden layer
  int actions = 25;
  // Initialisation: weights uniform in +-sqrt(6 / fan_in) (He), the output layer's scaled by
  // output_gain (a near-uniform initial policy), biases 0; drawn from Rng::stream(init_seed, 0,
  // "cnn_init"), so every agent built with the same seed starts from the same parameters.
  std::uint64_t init_seed = 1;
  double output_gain = 0.1;
};

class CnnPolicy final : public Policy {
 public:
  // Throws std::invalid_argument if a layer leaves no spatial extent.
  explicit CnnPolicy(CnnConfig cfg);
  std::string name() const override { return "cnn"; }
  const CnnConfig& config() const { return cfg_; }
  void probabilities(const Observation& obs, Eigen::VectorXd& out) const override;
  void accumulate_gradient(const Observation& obs, int action, double weight, double entropy_weight,
                           Params& grad) const override;
  std::unique_ptr<Policy> clone() const override;
  // Sets the parameters to the deterministic initialisation of config().init_seed.
  void initialize();
  // Multiply-accumulate count of one forward pass (for sizing and the benchmark).
  long forward_macs() const;

 private:
  struct Shape {
    int c, h, w;
  };
  struct ConvGeom {
    Shape in, conv_out, out;  // out: after the optional pool
    int k, stride, pad;
    bool pool;
    Eigen::Index w_off, b_off;
  };
  // Scratch of one forward pass, reused between calls (a policy is used by one thread).
  struct Workspace {
    std::vector<Eigen::MatrixXd> input;    // per conv layer: channels x (h * w)
    std::vector<Eigen::MatrixXd> cols;     // im2col of its input
    std::vector<Eigen::MatrixXd> act;      // after ReLU, before the pool
    std::vector<std::vector<int>> argmax;  // pool: the winning index into act per output
    Eigen::VectorXd flat, hidden_pre, hidden, logits, p;
  };
  void forward(const Observation& obs) const;

  CnnConfig cfg_;
  std::vector<ConvGeom> geom_;
  int flat_ = 0;
  Eigen::Index d1_w_ = 0, d1_b_ = 0, d2_w_ = 0, d2_b_ = 0;
  mutable Workspace ws_;
};

}  // namespace fedrl
