#include "envs/autonav/autonav.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "engine/input_error.hpp"
#include "engine/rng.hpp"
#include "scenarios/scenario.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

FloorPlan room(double half, double floor, double ceiling, double z) {
  const std::string text = "box " + std::to_string(-half) + " " + std::to_string(-half) + " " +
                           std::to_string(half) + " " + std::to_string(half) + "\nfloor " +
                           std::to_string(floor) + "\nceiling " + std::to_string(ceiling) +
                           "\nstart 0 0 " + std::to_string(z) + " 0\n";
  return parse_floorplan(text, "room.txt");
}

std::string error_of(const std::string& text) {
  return test::input_error_of([&] { parse_floorplan(text, "plan.txt"); });
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}
}  // namespace

TEST_CASE("floor plan parser: shapes, comments and bounds") {
  const FloorPlan f = parse_floorplan(
      "# a comment\nname hall\nfloor 0\nceiling 3 # trailing comment\nstart 1 1 1.5 90\n"
      "box 0 0 10 8\nwall 2 2 4 4\npoly 5 5 6 5 6 6\nngon 8 2 0.5 6 0\n",
      "dir/x.txt");
  CHECK(f.name == "hall");
  CHECK(f.walls.size() == 4 + 1 + 3 + 6);
  CHECK(f.start.yaw == doctest::Approx(std::numbers::pi / 2));
  CHECK(f.min_x == 0.0);
  CHECK(f.max_x == 10.0);
  CHECK(f.max_y == 8.0);
}

TEST_CASE("floor plan parser rejects bad files with file:line") {
  const std::string ok_tail = "start 1 1 1.5 0\nbox 0 0 10 10\n";
  CHECK(contains(error_of("box 0 0 10 10\nwindow 1 2\n" + ok_tail), "plan.txt:2:"));
  CHECK(contains(error_of("box 0 0 10 10\nwindow 1 2\n" + ok_tail), "\"window\""));
  CHECK(contains(error_of("wall 0 0 1\n" + ok_tail), "plan.txt:1:"));
  CHECK(contains(error_of("wall 0 0 1 x\n" + ok_tail), "\"x\""));
  CHECK(contains(error_of("wall 1 1 1 1\n" + ok_tail), "positive length"));
  CHECK(contains(error_of("box 0 0 10 10\n"), "start"));
  CHECK(contains(error_of("start 1 1 1.5 0\n"), "at least one wall"));
  CHECK(contains(error_of("start 1 1 1.5 0\nstart 2 2 1.5 0\nbox 0 0 10 10\n"), "plan.txt:2:"));
  CHECK(contains(error_of("start 0.2 5 1.5 0\nbox 0 0 10 10\n"), "0.5 m from every wall"));
  CHECK(contains(error_of("floor 2\nceiling 1\n" + ok_tail), "ceiling above floor"));
  CHECK(contains(error_of("start 1 1 2.9 0\nbox 0 0 10 10\n"), "floor-ceiling band"));
  CHECK(contains(error_of("ngon 5 5 1 2.5 0\n" + ok_tail), "sides"));
  CHECK(error_of(ok_tail).empty());
}

TEST_CASE("the shipped floor plans load and are 20-35 m across") {
  for (const char* n : {"indoor_twist", "indoor_frogeyes", "indoor_pyramid", "indoor_complex"}) {
    const FloorPlan f = load_floorplan(data_root() + "/envs/autonav/floorplans/" + n + ".txt");
    CHECK(f.name == n);
    const double across = std::max(f.max_x - f.min_x, f.max_y - f.min_y);
    CHECK(across >= 20.0);
    CHECK(across <= 35.0);
  }
}

TEST_CASE("ray casting: square room, drone at the centre facing a wall") {
  // Floor and ceiling far away: only the wall at x = 10 is seen. A pixel's ray direction is
  // (1, -t_col, t_row) (forward, right, up), so it meets x = 10 at range 10 * |(1, -t, r)|.
  AutoNavConfig cfg;
  AutoNav nav(room(10, -1000, 1000, 0), cfg);
  std::vector<float> img;
  nav.render(Pose{0, 0, 0, 0}, img);
  const double th = std::tan(40 * kDeg), tv = th * 18 / 32;
  for (int v = 0; v < 18; ++v)
    for (int u = 0; u < 32; ++u) {
      const double t = th * (2 * (u + 0.5) / 32 - 1), r = tv * (1 - 2 * (v + 0.5) / 18);
      const double expected = 10 * std::sqrt(1 + t * t + r * r) / 50;
      CHECK(img[static_cast<std::size_t>(v * 32 + u)] == doctest::Approx(expected).epsilon(1e-6));
    }
  // Facing +y (yaw 90 deg) from (0, 4): the wall y = 10 is 6 m ahead.
  nav.render(Pose{0, 4, 0, 90 * kDeg}, img);
  const double t15 = th * (2 * 15.5 / 32 - 1), r8 = tv * (1 - 2 * 8.5 / 18);
  CHECK(img[8 * 32 + 15] == doctest::Approx(6 * std::sqrt(1 + t15 * t15 + r8 * r8) / 50));
}

TEST_CASE("ray casting: floor, ceiling and the 50 m clip") {
  // A huge room: walls beyond 50 m; the drone 1 m above the floor, 2 m below the ceiling.
  AutoNav nav(room(500, 0, 3, 1), AutoNavConfig{});
  std::vector<float> img;
  nav.render(Pose{0, 0, 1, 0}, img);
  const double th = std::tan(40 * kDeg), tv = th * 18 / 32;
  const double t = th * (2 * 16.5 / 32 - 1);
  const double r_bottom = tv * (1 - 2 * 17.5 / 18), r_top = tv * (1 - 2 * 0.5 / 18);
  CHECK(
      img[17 * 32 + 16] ==
      doctest::Approx(std::min(50.0, std::sqrt(1 + t * t + r_bottom * r_bottom) / -r_bottom) / 50));
  CHECK(img[0 * 32 + 16] ==
        doctest::Approx(std::min(50.0, 2 * std::sqrt(1 + t * t + r_top * r_top) / r_top) / 50));
  // The middle rows look almost level: beyond 50 m, clipped to 1.
  CHECK(img[8 * 32 + 16] == 1.0f);
}

TEST_CASE("action geometry: 5x5 grid of pitch and yaw changes, 0.4 m along the new heading") {
  double pitch = 0, dyaw = 0;
  action_angles(12, pitch, dyaw);
  CHECK(pitch == 0.0);
  CHECK(dyaw == 0.0);
  action_angles(0, pitch, dyaw);  // top-left: nose up, turn left
  CHECK(pitch == doctest::Approx(-12 * kDeg));
  CHECK(dyaw == doctest::Approx(-2 * 53.3 / 5 * kDeg));
  action_angles(24, pitch, dyaw);
  CHECK(pitch == doctest::Approx(12 * kDeg));
  CHECK(dyaw == doctest::Approx(2 * 53.3 / 5 * kDeg));

  AutoNav nav(room(20, 0, 4, 2), AutoNavConfig{});
  Rng rng(1);
  nav.set_pose(Pose{0, 0, 2, 0});
  StepResult r = nav.step(14, rng);  // row 2, column 4: level, turn right 21.32 deg
  CHECK_FALSE(r.done);
  const double yaw = -2 * 53.3 / 5 * kDeg;
  CHECK(nav.pose().yaw == doctest::Approx(yaw));
  CHECK(nav.pose().x == doctest::Approx(0.4 * std::cos(yaw)));
  CHECK(nav.pose().y == doctest::Approx(0.4 * std::sin(yaw)));
  CHECK(nav.pose().z == doctest::Approx(2.0));
  r = nav.step(2, rng);  // row 0, column 2: nose up 12 deg, no turn
  CHECK(nav.pose().yaw == doctest::Approx(yaw));
  CHECK(nav.pose().z == doctest::Approx(2.0 + 0.4 * std::sin(12 * kDeg)));
  CHECK(nav.progress() == doctest::Approx(0.8));
  CHECK(nav.path().size() == 3);
}

TEST_CASE("action noise draws from the Rng; without it the Rng is untouched") {
  AutoNavConfig cfg;
  AutoNav a(room(20, 0, 4, 2), cfg);
  Rng r1(5);
  a.step(12, r1);
  Rng fresh(5);
  CHECK(r1.next_u64() == fresh.next_u64());
  cfg.action_noise = true;
  AutoNav b(room(20, 0, 4, 2), cfg), c(room(20, 0, 4, 2), cfg);
  Rng r2(1), r3(2);
  b.step(12, r2);
  c.step(12, r3);
  CHECK(b.pose().yaw != c.pose().yaw);
  CHECK(std::abs(b.pose().yaw) <= 53.3 / 5 / 6 * kDeg);
  CHECK(std::abs(b.pose().z - 2.0) <= 0.4 * std::sin(30.0 / 5 / 6 * kDeg) + 1e-12);
}

TEST_CASE("reward C: mean of the lowest 5% of the centre window") {
  // 32 x 18, window 0.5: columns 8..23, rows 4..12 (16 x 9 = 144 values, 5% -> 8 values).
  std::vector<float> img(32 * 18, 1.0f);
  for (int i = 0; i < 8; ++i) img[static_cast<std::size_t>((5 + i) * 32 + 10)] = 0.1f * (i + 1);
  img[0] = 0.0f;            // outside the window: ignored
  img[2 * 32 + 10] = 0.0f;  // row 2: outside
  CHECK(center_clearance(img, 32, 18, 0.5) == doctest::Approx(0.45));
  img[12 * 32 + 23] = 0.05f;  // the window's last pixel replaces the largest of the eight
  CHECK(center_clearance(img, 32, 18, 0.5) == doctest::Approx((3.6 - 0.8 + 0.05) / 8));
}

TEST_CASE("crashes: a wall ahead within 3.5 m, crossing a wall, the floor") {
  AutoNav nav(room(10, 0, 3, 1.5), AutoNavConfig{});
  Rng rng(1);
  // Facing the wall x = 10 from 5 m: a step to 4.6 m is safe, C = 4.6 m / 50 about 0.092.
  nav.set_pose(Pose{5, 0, 1.5, 0});
  StepResult r = nav.step(12, rng);
  CHECK_FALSE(r.done);
  CHECK(r.reward > 0.07);
  CHECK(r.reward < 0.1);
  CHECK(nav.progress() == doctest::Approx(0.4));
  // From 3.8 m: after the step the wall is 3.4 m ahead, C < 0.07: a crash.
  nav.set_pose(Pose{6.2, 0, 1.5, 0});
  r = nav.step(12, rng);
  CHECK(r.done);
  CHECK(r.reward == -1.0);
  CHECK(nav.crashed());
  CHECK(nav.progress() == 0.0);
  // Sideways to a wall 0.5 m away, turning into it: the move ends within the radius.
  CHECK(nav.touches_wall(0, 9.5, 0, 9.8));
  CHECK(nav.touches_wall(0, 9.9, 0, 10.2));  // crosses it
  CHECK_FALSE(nav.touches_wall(0, 0, 0.4, 0));
  // Close to the floor, nose down: crash.
  nav.set_pose(Pose{0, 0, 0.35, 0});
  r = nav.step(22, rng);
  CHECK(r.done);
  // OppositeGoal pays the negation.
  nav.set_objective(Objective::kOpposite);
  nav.set_pose(Pose{6.2, 0, 1.5, 0});
  CHECK(nav.step(12, rng).reward == 1.0);
  nav.set_pose(Pose{5, 0, 1.5, 0});
  r = nav.step(12, rng);
  CHECK(r.reward < -0.07);
}

TEST_CASE("reset: the start pose, jitter kept clear of walls, deterministic") {
  const FloorPlan f = load_floorplan(data_root() + "/envs/autonav/floorplans/indoor_twist.txt");
  AutoNavConfig cfg;
  cfg.start_jitter = 0.5;
  cfg.start_yaw_jitter = 10;
  AutoNav a(f, cfg), b(f, cfg);
  Rng r1(3), r2(3);
  a.reset(r1);
  b.reset(r2);
  CHECK(a.pose().x == b.pose().x);
  CHECK(a.pose().yaw == b.pose().yaw);
  CHECK(std::abs(a.pose().x - f.start.x) <= 0.5);
  CHECK(a.pose().x != f.start.x);
  CHECK(a.observation().features.size() == 32 * 18);
}

TEST_CASE("every shipped floor plan: a random rollout terminates and stays inside") {
  for (const char* n : {"indoor_twist", "indoor_frogeyes", "indoor_pyramid", "indoor_complex"}) {
    const FloorPlan f = load_floorplan(data_root() + "/envs/autonav/floorplans/" + n + ".txt");
    AutoNav nav(f, AutoNavConfig{});
    Rng rng(11);
    for (int ep = 0; ep < 20; ++ep) {
      nav.reset(rng);
      bool done = false;
      for (int t = 0; t < 2000 && !done; ++t) {
        done = nav.step(static_cast<int>(rng.uniform_int(25)), rng).done;
        CHECK(nav.pose().x > f.min_x);
        CHECK(nav.pose().x < f.max_x);
      }
      CHECK(done);
    }
  }
}
