// The [autonav] section of the scenario reference (SPEC section 6), and building the typed
// AutoNav part of a Scenario from it.
#include <fmt/core.h>

#include "scenarios/autonav/autonav.hpp"
#include "scenarios/input_error.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

void declare_autonav_params(std::vector<ParamSpec>& v) {
  using T = ParamType;
  using IL = std::vector<std::int64_t>;
  using SL = std::vector<std::string>;
  v.push_back(make_spec("autonav.floorplans", T::kStringList,
                        SL{"indoor_twist", "indoor_frogeyes", "indoor_pyramid", "indoor_complex"},
                        "",
                        "floor plan per agent (cycled): a shipped name or a path relative to the "
                        "scenario file"));
  v.push_back(make_spec("autonav.image_width", T::kInt, std::int64_t{32}, "pixels",
                        "depth image width", 8.0, 256.0));
  v.push_back(make_spec("autonav.image_height", T::kInt, std::int64_t{18}, "pixels",
                        "depth image height", 4.0, 256.0));
  v.push_back(make_spec("autonav.fov", T::kDouble, 80.0, "deg", "camera horizontal field of view",
                        10.0, 170.0));
  v.push_back(make_spec("autonav.max_depth", T::kDouble, 50.0, "m",
                        "depth is clipped at this range and divided by it", 0.0, std::nullopt, {},
                        true));
  v.push_back(make_spec("autonav.crash_threshold", T::kDouble, 0.07, "",
                        "crash when C (scaled depth) falls below this", 0.0, 1.0));
  v.push_back(make_spec("autonav.window", T::kDouble, 0.5, "",
                        "centre window for C: width and height as a fraction of the image", 0.0,
                        1.0, {}, true));
  v.push_back(make_spec("autonav.step", T::kDouble, 0.4, "m",
                        "horizontal distance moved per action", 0.0, 5.0, {}, true));
  v.push_back(make_spec("autonav.radius", T::kDouble, 0.3, "m",
                        "drone radius: closer to a wall, the floor or the ceiling is a crash", 0.0,
                        2.0));
  v.push_back(make_spec("autonav.action_noise", T::kBool, false, "",
                        "uniform noise of +-1/6 of an action step on pitch and yaw"));
  v.push_back(make_spec("autonav.start_jitter", T::kDouble, 0.0, "m",
                        "uniform jitter of the start position on x and y", 0.0, 5.0));
  v.push_back(make_spec("autonav.start_yaw_jitter", T::kDouble, 0.0, "deg",
                        "uniform jitter of the start heading", 0.0, 180.0));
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

void build_autonav(const ParamSet& p, Scenario& s) {
  AutoNavConfig& c = s.autonav;
  c.image_width = static_cast<int>(p.get_int("autonav.image_width"));
  c.image_height = static_cast<int>(p.get_int("autonav.image_height"));
  c.fov_h = p.get_double("autonav.fov");
  c.max_depth = p.get_double("autonav.max_depth");
  c.crash_threshold = p.get_double("autonav.crash_threshold");
  c.window = p.get_double("autonav.window");
  c.step = p.get_double("autonav.step");
  c.radius = p.get_double("autonav.radius");
  c.action_noise = p.get_bool("autonav.action_noise");
  c.start_jitter = p.get_double("autonav.start_jitter");
  c.start_yaw_jitter = p.get_double("autonav.start_yaw_jitter");

  const auto& plans = p.get_string_list("autonav.floorplans");
  if (plans.empty()) p.fail("autonav.floorplans", "at least one floor plan", "an empty array");
  for (std::size_t i = 0; i < static_cast<std::size_t>(s.n_agents); ++i) {
    const std::string path =
        resolve_data_file(p, plans[i % plans.size()], "scenarios/autonav/floorplans");
    try {
      s.floorplans.push_back(load_floorplan(path));
    } catch (const InputError& e) {
      throw InputError(
          fmt::format("{}: autonav.floorplans: {}", p.location("autonav.floorplans"), e.what()));
    }
  }

  CnnConfig& n = s.cnn;
  n.in_channels = 1;
  n.in_height = c.image_height;
  n.in_width = c.image_width;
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
  n.actions = kAutoNavActions;
  n.init_seed = static_cast<std::uint64_t>(p.get_int("autonav.init_seed"));
  n.output_gain = p.get_double("autonav.output_gain");
}

}  // namespace fedrl
