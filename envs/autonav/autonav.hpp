// AutoNav-lite (SPEC section 6): a drone flies through an indoor floor plan, seeing a depth
// image from its front camera; no goal, it should fly as far as it can without crashing.
// Units: metres, radians inside the code (degrees only in files and scenario keys).
// World frame: x east, y north, z up; yaw counter-clockwise from +x.
#pragma once

#include <string>
#include <vector>

#include "envs/environment.hpp"

namespace fedrl {

struct Segment {
  double x1, y1, x2, y2;  // m
};

struct Pose {
  double x = 0, y = 0, z = 0;  // m
  double yaw = 0;              // rad
};

struct FloorPlan {
  std::string name;                   // from the `name` line (else the file stem)
  std::vector<Segment> walls;         // vertical walls from floor to ceiling
  double floor = 0.0, ceiling = 3.0;  // m
  Pose start;
  // Bounding box of the walls, m.
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
};

// Parses a floor plan (format in envs/autonav/README.md): one statement a line, '#' starts
// a comment. Throws InputError "FILE:LINE: expected ..., found ..." for an unknown statement, a
// wrong field count, a non-number, a degenerate wall, ceiling <= floor, a missing or repeated
// start, no walls, or a start pose outside the floor-ceiling band or within 0.5 m of a wall.
FloorPlan parse_floorplan(const std::string& text, const std::string& file);
FloorPlan load_floorplan(const std::string& path);

struct AutoNavConfig {
  int image_width = 32, image_height = 18;  // pixels
  double fov_h = 80.0;                      // camera horizontal field of view, deg
  double max_depth = 50.0;                  // m; depth is clipped here and divided by it
  double crash_threshold = 0.07;            // C below this (scaled depth) is a crash
  double window = 0.5;        // the centre window's width and height, as a fraction of the image
  double step = 0.4;          // m moved per action
  double radius = 0.3;        // m; touching a wall, the floor or the ceiling closer is a crash
  bool action_noise = false;  // uniform noise of +-1/6 of an action step on both angles
  double start_jitter = 0.0;  // m; uniform in [-j, j] on x and y at reset
  double start_yaw_jitter = 0.0;  // deg; uniform in [-j, j] at reset
};

// Action grid: 5 x 5 over the image; action a = 5 * row + col, row 0 at the top.
constexpr int kAutoNavActions = 25;
constexpr double kActionFovV = 30.0;  // deg; pitch step = kActionFovV / 5
constexpr double kActionFovH = 53.3;  // deg; yaw step = kActionFovH / 5

// The geometry of an action without noise: pitch (rad, positive = nose down, as image rows grow
// downwards) and yaw change (rad, positive = to the right, i.e. clockwise seen from above).
void action_angles(int action, double& pitch, double& yaw_change);

// C: the mean of the lowest 5% (at least one) of the depth values in the centre window of a
// row-major height x width image (values in [0, 1]).
double center_clearance(const std::vector<float>& depth, int width, int height, double window);

class AutoNav final : public Environment {
 public:
  AutoNav(FloorPlan plan, AutoNavConfig cfg);
  std::string name() const override { return "autonav:" + plan_.name; }
  int num_actions() const override { return kAutoNavActions; }
  int num_states() const override { return 0; }
  std::vector<int> feature_shape() const override {
    return {1, cfg_.image_height, cfg_.image_width};
  }
  void reset(Rng& rng) override;
  const Observation& observation() const override { return obs_; }
  // Reward (kNormal): -1 and the episode ends on a crash (the move touches a wall, floor or
  // ceiling within `radius`, or C < crash_threshold in the new image); otherwise C.
  // kOpposite (the OppositeGoal adversary) pays the negation: +1 for a crash (which still ends
  // the episode), -C for every safe step, so that agent learns to crash as soon as it can.
  StepResult step(int action, Rng& rng) override;
  void set_objective(Objective o) override { objective_ = o; }
  // Horizontal metres flown in this episode.
  double progress() const override { return flown_; }
  std::unique_ptr<Environment> clone() const override;

  const FloorPlan& plan() const { return plan_; }
  const AutoNavConfig& config() const { return cfg_; }
  const Pose& pose() const { return pose_; }
  // Places the drone (no jitter) and renders its image; for tests and tools.
  void set_pose(const Pose& p);
  // The horizontal positions of this episode, the start first.
  const std::vector<std::pair<double, double>>& path() const { return path_; }
  bool crashed() const { return crashed_; }
  // Ray-casts the depth image at pose p into out (height x width, row-major, scaled to [0, 1]).
  void render(const Pose& p, std::vector<float>& out) const;
  // Whether a horizontal move from (x0, y0) to (x1, y1) crosses a wall or ends within radius.
  bool touches_wall(double x0, double y0, double x1, double y1) const;

 private:
  FloorPlan plan_;
  AutoNavConfig cfg_;
  Objective objective_ = Objective::kNormal;
  Pose pose_;
  double flown_ = 0.0;
  bool crashed_ = false;
  Observation obs_;
  std::vector<std::pair<double, double>> path_;
  std::vector<double> col_tan_, row_tan_;  // pinhole offsets of the pixel centres
};

}  // namespace fedrl
