#include "agents/policies.hpp"

#include <fmt/core.h>

#include "engine/check.hpp"

namespace fedrl {

ParamSpecs policy_params() {
  using T = ParamType;
  using IL = std::vector<std::int64_t>;
  ParamSpecs v;
  v.push_back(make_spec(
      "federation.init_value", T::kDouble, 0.0, "",
      "every agent's initial parameter value, tabular policies (the CNN: autonav.init_seed)"));
  v.push_back(make_spec("autonav.conv_channels", T::kIntList, IL{4, 8, 8}, "",
                        "output channels of each conv layer (the list sets the layer count)", 1.0,
                        256.0));
  v.push_back(make_spec("autonav.conv_kernels", T::kIntList, IL{5, 3, 3}, "",
                        "odd square kernel size per conv layer (one value: all)", 1.0, 15.0));
  v.push_back(make_spec("autonav.conv_strides", T::kIntList, IL{2, 1, 1}, "",
                        "stride per conv layer (one value: all)", 1.0, 4.0));
  v.push_back(make_spec("autonav.conv_pool", T::kIntList, IL{0, 1, 1}, "",
                        "1: a 2x2 max-pool after that conv layer, 0: none (one value: all)", 0.0,
                        1.0));
  v.push_back(make_spec("autonav.hidden", T::kInt, std::int64_t{32}, "units",
                        "units of the dense hidden layer", 1.0, 4096.0));
  v.push_back(make_spec("autonav.init_seed", T::kInt, std::int64_t{1}, "",
                        "seed of the network's initial parameters (the same for every agent)",
                        0.0));
  v.push_back(make_spec("autonav.output_gain", T::kDouble, 0.1, "",
                        "scale of the output layer's initial weights (small: near-uniform policy)",
                        0.0));
  v.push_back(make_spec("policy.hidden", T::kIntList, IL{16, 16}, "units",
                        "mlp (feature-vector tasks): units of each hidden layer (the list sets "
                        "the layer count; [] a linear policy)",
                        1.0, 65536.0));
  v.push_back(make_spec("policy.activation", T::kString, std::string("relu"), "",
                        "mlp: the hidden layers' activation", std::nullopt, std::nullopt,
                        {"relu", "tanh"}));
  v.push_back(make_spec("policy.output_tanh", T::kBool, true, "",
                        "mlp: tanh on the output layer (the logits, or the Gaussian mean)"));
  v.push_back(make_spec("policy.log_std_init", T::kDouble, 0.0, "",
                        "mlp, continuous actions: the initial log standard deviation of the "
                        "Gaussian head (state-independent parameters)",
                        -20.0, 20.0));
  v.push_back(make_spec("policy.init_seed", T::kInt, std::int64_t{1}, "",
                        "mlp: seed of the initial weights, U(-1/sqrt(fan_in), 1/sqrt(fan_in)) "
                        "(the same for every agent)",
                        0.0));
  return v;
}

namespace {
std::vector<std::int64_t> per_layer(const ParamSet& p, const std::string& key, std::size_t n) {
  const auto& v = p.get_int_list(key);
  if (v.size() == 1) return std::vector<std::int64_t>(n, v.front());
  if (v.size() == n) return v;
  p.fail(key, fmt::format("1 value or {} values (one per conv layer)", n),
         fmt::format("{} values", v.size()));
}
}  // namespace

CnnConfig cnn_config(const ParamSet& p, const std::vector<int>& shape, int actions) {
  FEDRL_CHECK_EQ(shape.size(), std::size_t{3});
  CnnConfig n;
  n.in_channels = shape[0];
  n.in_height = shape[1];
  n.in_width = shape[2];
  const auto& ch = p.get_int_list("autonav.conv_channels");
  if (ch.empty()) p.fail("autonav.conv_channels", "at least one conv layer", "an empty array");
  const auto kernels = per_layer(p, "autonav.conv_kernels", ch.size());
  const auto strides = per_layer(p, "autonav.conv_strides", ch.size());
  const auto pools = per_layer(p, "autonav.conv_pool", ch.size());
  n.conv.clear();
  int h = n.in_height, w = n.in_width;
  for (std::size_t l = 0; l < ch.size(); ++l) {
    if (kernels[l] % 2 == 0)
      p.fail("autonav.conv_kernels", "odd kernel sizes", std::to_string(kernels[l]));
    ConvLayerSpec L{static_cast<int>(ch[l]), static_cast<int>(kernels[l]),
                    static_cast<int>(strides[l]), pools[l] != 0};
    h = (h + 2 * (L.kernel / 2) - L.kernel) / L.stride + 1;
    w = (w + 2 * (L.kernel / 2) - L.kernel) / L.stride + 1;
    if (L.pool) h /= 2, w /= 2;
    if (h < 1 || w < 1)
      p.fail("autonav.conv_channels",
             fmt::format("conv layers that leave a spatial extent of the {}x{} image", n.in_height,
                         n.in_width),
             fmt::format("nothing left after layer {}", l + 1));
    n.conv.push_back(L);
  }
  n.hidden = static_cast<int>(p.get_int("autonav.hidden"));
  n.actions = actions;
  n.init_seed = static_cast<std::uint64_t>(p.get_int("autonav.init_seed"));
  n.output_gain = p.get_double("autonav.output_gain");
  return n;
}

MlpConfig mlp_config(const ParamSet& p, const Environment& env) {
  MlpConfig c;
  c.obs_dim = env.feature_shape().at(0);
  c.hidden.clear();
  for (std::int64_t h : p.get_int_list("policy.hidden")) c.hidden.push_back(static_cast<int>(h));
  c.activation = parse_mlp_activation(p.get_string("policy.activation"));
  c.output_tanh = p.get_bool("policy.output_tanh");
  c.actions = env.num_actions();
  c.action_dim = env.num_actions() > 0 ? 0 : env.action_dim();
  c.log_std_init = p.get_double("policy.log_std_init");
  c.init_seed = static_cast<std::uint64_t>(p.get_int("policy.init_seed"));
  return c;
}

std::unique_ptr<Policy> make_policy(const ParamSet& p, const Environment& env) {
  const std::vector<int> shape = env.feature_shape();
  if (shape.size() == 1) return std::make_unique<MlpPolicy>(mlp_config(p, env));
  if (shape.size() == 3) {
    auto cnn = std::make_unique<CnnPolicy>(cnn_config(p, shape, env.num_actions()));
    return cnn;  // initialised from autonav.init_seed
  }
  FEDRL_CHECK(env.num_states() > 0);
  auto t = std::make_unique<TabularSoftmaxPolicy>(env.num_states(), env.num_actions());
  t->params().setConstant(p.get_double("federation.init_value"));
  return t;
}

}  // namespace fedrl
