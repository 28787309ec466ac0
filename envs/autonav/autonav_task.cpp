// The autonav task (env.kind = "autonav", SPEC 6): AutoNav-lite, one floor plan per agent
// (cycled over autonav.floorplans), the drone and camera from the autonav.* keys; its progress
// metric is the mean safe flight (metres flown before a crash), and it draws the evaluation
// flights over the floor plans (trajectories.svg). The policy network's keys (autonav.conv_* and
// the others of CnnPolicy) belong to the CNN policy (agents/cnn_policy.cpp).
#include <fmt/core.h>

#include "engine/input_error.hpp"
#include "envs/autonav/autonav.hpp"
#include "envs/autonav/trajectory_svg.hpp"
#include "envs/task.hpp"

namespace fedrl {
namespace {
constexpr int kSvgPathsPerAgent = 4;  // evaluation paths drawn per agent in trajectories.svg

// One panel per agent: the agent's first kSvgPathsPerAgent evaluation paths on its floor plan.
class FlightSketch final : public EvaluationSketch {
 public:
  explicit FlightSketch(const std::vector<FloorPlan>& plans) : plans_(plans) {}
  void episode(int, const Environment& env, int episode) override {
    if (episode < kSvgPathsPerAgent)
      panel_.paths.push_back(dynamic_cast<const AutoNav&>(env).path());
  }
  void agent_done(int agent, const std::string& role, double msf) override {
    const FloorPlan& plan = plans_.at(static_cast<std::size_t>(agent));
    panel_.title = fmt::format("agent {} {}, {}, MSF {:.1f} m", agent, plan.name, role, msf);
    panel_.plan = &plan;
    panels_.push_back(std::move(panel_));
    panel_ = TrajectoryPanel{};
  }
  std::string file_name() const override { return "trajectories.svg"; }
  std::string render() const override { return trajectories_svg(panels_); }

 private:
  const std::vector<FloorPlan>& plans_;
  std::vector<TrajectoryPanel> panels_;
  TrajectoryPanel panel_;  // the agent being evaluated
};

class AutoNavTask final : public Task {
 public:
  explicit AutoNavTask(const TaskConfig& cfg) {
    const ParamSet& p = cfg.params;
    AutoNavConfig& c = config_;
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
    for (std::size_t i = 0; i < static_cast<std::size_t>(cfg.n_agents); ++i) {
      const std::string path =
          resolve_data_file(p, plans[i % plans.size()], "envs/autonav/floorplans");
      try {
        plans_.push_back(load_floorplan(path));
      } catch (const InputError& e) {
        throw InputError(
            fmt::format("{}: autonav.floorplans: {}", p.location("autonav.floorplans"), e.what()));
      }
    }
  }
  int max_steps() const override { return 100; }
  std::unique_ptr<Environment> make(int agent) const override {
    return std::make_unique<AutoNav>(plans_.at(static_cast<std::size_t>(agent)), config_);
  }
  std::string progress_metric() const override { return "mean_safe_flight"; }
  std::unique_ptr<EvaluationSketch> sketch() const override {
    return std::make_unique<FlightSketch>(plans_);
  }

 private:
  AutoNavConfig config_;
  std::vector<FloorPlan> plans_;  // per agent
};
}  // namespace

ParamSpecs autonav_params() {
  using T = ParamType;
  using SL = std::vector<std::string>;
  ParamSpecs v;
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
  return v;
}

std::unique_ptr<Task> make_autonav_task(const TaskConfig& cfg) {
  return std::make_unique<AutoNavTask>(cfg);
}

}  // namespace fedrl
