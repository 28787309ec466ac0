#include "envs/autonav/autonav.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "engine/check.hpp"
#include "engine/files.hpp"
#include "engine/fmath.hpp"
#include "engine/input_error.hpp"
#include "engine/rng.hpp"

namespace fedrl {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kStartClearance = 0.5;  // m; the start pose must be this far from any wall

double cross(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

// Distance from point p to segment s.
double point_segment_distance(double px, double py, const Segment& s) {
  const double ex = s.x2 - s.x1, ey = s.y2 - s.y1;
  const double len2 = ex * ex + ey * ey;
  double t = len2 > 0 ? ((px - s.x1) * ex + (py - s.y1) * ey) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double dx = s.x1 + t * ex - px, dy = s.y1 + t * ey - py;
  return std::sqrt(dx * dx + dy * dy);
}

// Whether closed segments a-b and s intersect (collinear overlaps count).
bool segments_intersect(double ax, double ay, double bx, double by, const Segment& s) {
  auto orient = [](double px, double py, double qx, double qy, double rx, double ry) {
    const double v = cross(qx - px, qy - py, rx - px, ry - py);
    return v > 0 ? 1 : (v < 0 ? -1 : 0);
  };
  auto on_seg = [](double px, double py, double qx, double qy, double rx, double ry) {
    return std::min(px, qx) <= rx && rx <= std::max(px, qx) && std::min(py, qy) <= ry &&
           ry <= std::max(py, qy);
  };
  const int o1 = orient(ax, ay, bx, by, s.x1, s.y1), o2 = orient(ax, ay, bx, by, s.x2, s.y2);
  const int o3 = orient(s.x1, s.y1, s.x2, s.y2, ax, ay),
            o4 = orient(s.x1, s.y1, s.x2, s.y2, bx, by);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && on_seg(ax, ay, bx, by, s.x1, s.y1)) return true;
  if (o2 == 0 && on_seg(ax, ay, bx, by, s.x2, s.y2)) return true;
  if (o3 == 0 && on_seg(s.x1, s.y1, s.x2, s.y2, ax, ay)) return true;
  if (o4 == 0 && on_seg(s.x1, s.y1, s.x2, s.y2, bx, by)) return true;
  return false;
}

double min_wall_distance(const FloorPlan& f, double x, double y) {
  double d = 1e300;
  for (const auto& w : f.walls) d = std::min(d, point_segment_distance(x, y, w));
  return d;
}
}  // namespace

FloorPlan parse_floorplan(const std::string& text, const std::string& file) {
  FloorPlan f;
  f.name = file_stem(file);
  std::istringstream in(text);
  std::string line;
  int lineno = 0, start_line = 0, floor_line = 0;
  bool have_start = false;
  auto fail = [&](int ln, const std::string& expected, const std::string& found) {
    throw InputError(input_message(file, ln, "", expected, found));
  };
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    std::vector<std::string> fields;
    for (std::string t; ls >> t;) fields.push_back(t);
    auto numbers = [&](std::size_t min_count, bool exact, const std::string& what) {
      if (exact ? fields.size() != min_count : fields.size() < min_count)
        fail(lineno, fmt::format("'{}' followed by {}", word, what),
             fmt::format("{} fields", fields.size()));
      std::vector<double> v;
      for (const auto& t : fields) {
        char* end = nullptr;
        const double d = std::strtod(t.c_str(), &end);
        if (end == t.c_str() || *end != '\0' || !std::isfinite(d))
          fail(lineno, fmt::format("a number in '{}'", word), fmt::format("\"{}\"", t));
        v.push_back(d);
      }
      return v;
    };
    auto add_wall = [&](double x1, double y1, double x2, double y2) {
      if (x1 == x2 && y1 == y2)
        fail(lineno, "a wall of positive length", "both ends at the same point");
      f.walls.push_back(Segment{x1, y1, x2, y2});
    };
    if (word == "name") {
      if (fields.size() != 1)
        fail(lineno, "'name' followed by one word", fmt::format("{} fields", fields.size()));
      f.name = fields[0];
    } else if (word == "floor") {
      f.floor = numbers(1, true, "a height (m)")[0];
      floor_line = lineno;
    } else if (word == "ceiling") {
      f.ceiling = numbers(1, true, "a height (m)")[0];
      floor_line = lineno;
    } else if (word == "start") {
      if (have_start) fail(lineno, "one 'start' line", "a second one");
      const auto v = numbers(4, true, "x y z (m) and yaw (deg)");
      f.start = Pose{v[0], v[1], v[2], v[3] * kDeg};
      have_start = true;
      start_line = lineno;
    } else if (word == "wall") {
      const auto v = numbers(4, true, "x1 y1 x2 y2 (m)");
      add_wall(v[0], v[1], v[2], v[3]);
    } else if (word == "box") {
      const auto v = numbers(4, true, "x1 y1 x2 y2 (m, opposite corners)");
      if (v[0] == v[2] || v[1] == v[3])
        fail(lineno, "a box with positive width and height", "a flat box");
      add_wall(v[0], v[1], v[2], v[1]);
      add_wall(v[2], v[1], v[2], v[3]);
      add_wall(v[2], v[3], v[0], v[3]);
      add_wall(v[0], v[3], v[0], v[1]);
    } else if (word == "poly") {
      const auto v = numbers(6, false, "at least three x y vertices (m)");
      if (v.size() % 2 != 0)
        fail(lineno, "an even number of coordinates in 'poly'", std::to_string(v.size()));
      const std::size_t n = v.size() / 2;
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t j = (i + 1) % n;
        add_wall(v[2 * i], v[2 * i + 1], v[2 * j], v[2 * j + 1]);
      }
    } else if (word == "ngon") {
      const auto v = numbers(5, true, "cx cy (m) radius (m) sides rotation (deg)");
      const int n = static_cast<int>(v[3]);
      if (v[2] <= 0 || n < 3 || static_cast<double>(n) != v[3])
        fail(lineno, "a positive radius and an integer number of sides >= 3",
             fmt::format("radius {}, sides {}", fields[2], fields[3]));
      for (int i = 0; i < n; ++i) {
        const double a0 = v[4] * kDeg + 2 * std::numbers::pi * i / n;
        const double a1 = v[4] * kDeg + 2 * std::numbers::pi * (i + 1) / n;
        add_wall(v[0] + v[2] * std::cos(a0), v[1] + v[2] * std::sin(a0), v[0] + v[2] * std::cos(a1),
                 v[1] + v[2] * std::sin(a1));
      }
    } else {
      fail(lineno, "a statement name, floor, ceiling, start, wall, box, poly or ngon",
           fmt::format("\"{}\"", word));
    }
  }
  if (f.walls.empty()) fail(lineno, "at least one wall", "none");
  if (!have_start) fail(lineno, "a 'start x y z yaw' line", "none");
  if (!(f.ceiling > f.floor))
    fail(floor_line, "ceiling above floor",
         fmt::format("floor {}, ceiling {}", f.floor, f.ceiling));
  if (!(f.start.z > f.floor + kStartClearance && f.start.z < f.ceiling - kStartClearance))
    fail(start_line, "a start height at least 0.5 m inside the floor-ceiling band",
         fmt::format("z = {}", f.start.z));
  if (min_wall_distance(f, f.start.x, f.start.y) < kStartClearance)
    fail(start_line, "a start position at least 0.5 m from every wall",
         fmt::format("{} m", min_wall_distance(f, f.start.x, f.start.y)));
  f.min_x = f.max_x = f.walls[0].x1;
  f.min_y = f.max_y = f.walls[0].y1;
  for (const auto& w : f.walls) {
    f.min_x = std::min({f.min_x, w.x1, w.x2});
    f.max_x = std::max({f.max_x, w.x1, w.x2});
    f.min_y = std::min({f.min_y, w.y1, w.y2});
    f.max_y = std::max({f.max_y, w.y1, w.y2});
  }
  return f;
}

FloorPlan load_floorplan(const std::string& path) {
  return parse_floorplan(read_input_file(path, "a floor plan file"), path);
}

void action_angles(int action, double& pitch, double& yaw_change) {
  FEDRL_CHECK(action >= 0 && action < kAutoNavActions);
  const int r = action / 5, c = action % 5;
  pitch = kActionFovV / 5.0 * (r - 2) * kDeg;
  yaw_change = kActionFovH / 5.0 * (c - 2) * kDeg;
}

double center_clearance(const std::vector<float>& depth, int width, int height, double window) {
  const int ww = std::max(1, static_cast<int>(fm::lround(width * window)));
  const int wh = std::max(1, static_cast<int>(fm::lround(height * window)));
  const int c0 = (width - ww) / 2, r0 = (height - wh) / 2;
  std::vector<float> v;
  v.reserve(static_cast<std::size_t>(ww * wh));
  for (int r = r0; r < r0 + wh; ++r)
    for (int c = c0; c < c0 + ww; ++c) v.push_back(depth[static_cast<std::size_t>(r * width + c)]);
  const std::size_t k = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(0.05 * static_cast<double>(v.size()))));
  std::partial_sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  double sum = 0.0;
  for (std::size_t i = 0; i < k; ++i) sum += v[i];
  return sum / static_cast<double>(k);
}

AutoNav::AutoNav(FloorPlan plan, AutoNavConfig cfg) : plan_(std::move(plan)), cfg_(cfg) {
  FEDRL_CHECK(cfg_.image_width > 0 && cfg_.image_height > 0);
  const double th = std::tan(cfg_.fov_h * kDeg / 2.0);
  const double tv = th * cfg_.image_height / cfg_.image_width;  // square pixels
  for (int u = 0; u < cfg_.image_width; ++u)
    col_tan_.push_back(th * (2.0 * (u + 0.5) / cfg_.image_width - 1.0));
  for (int v = 0; v < cfg_.image_height; ++v)
    row_tan_.push_back(tv * (1.0 - 2.0 * (v + 0.5) / cfg_.image_height));
  obs_.features.assign(static_cast<std::size_t>(cfg_.image_width * cfg_.image_height), 1.0f);
  set_pose(plan_.start);
}

void AutoNav::render(const Pose& p, std::vector<float>& out) const {
  const int w = cfg_.image_width, h = cfg_.image_height;
  out.resize(static_cast<std::size_t>(w * h));
  const double fx = std::cos(p.yaw), fy = std::sin(p.yaw);
  const double rx = fy, ry = -fx;  // the camera's right, clockwise from forward
  const double below = p.z - plan_.floor, above = plan_.ceiling - p.z;
  for (int u = 0; u < w; ++u) {
    // Horizontal ray of this column: d = forward + tan * right, |d_xy| = lxy.
    const double t = col_tan_[static_cast<std::size_t>(u)];
    const double lxy = std::sqrt(1.0 + t * t);
    const double dx = (fx + t * rx) / lxy, dy = (fy + t * ry) / lxy;
    double hd = 1e300;  // horizontal distance to the nearest wall along (dx, dy)
    for (const auto& s : plan_.walls) {
      const double ex = s.x2 - s.x1, ey = s.y2 - s.y1;
      const double den = cross(dx, dy, ex, ey);
      if (den == 0.0) continue;
      const double qx = s.x1 - p.x, qy = s.y1 - p.y;
      const double tt = cross(qx, qy, ex, ey) / den;
      const double ss = cross(qx, qy, dx, dy) / den;
      if (tt > 0.0 && ss >= 0.0 && ss <= 1.0) hd = std::min(hd, tt);
    }
    for (int v = 0; v < h; ++v) {
      // Vertical rise per horizontal metre along this pixel's ray.
      const double slope = row_tan_[static_cast<std::size_t>(v)] / lxy;
      double dist_h = hd;
      if (slope < 0.0) dist_h = std::min(dist_h, below / -slope);
      if (slope > 0.0) dist_h = std::min(dist_h, above / slope);
      const double range = dist_h * std::sqrt(1.0 + slope * slope);
      out[static_cast<std::size_t>(v * w + u)] =
          static_cast<float>(std::min(range, cfg_.max_depth) / cfg_.max_depth);
    }
  }
}

bool AutoNav::touches_wall(double x0, double y0, double x1, double y1) const {
  for (const auto& s : plan_.walls) {
    if (segments_intersect(x0, y0, x1, y1, s)) return true;
    if (point_segment_distance(x1, y1, s) < cfg_.radius) return true;
  }
  return false;
}

void AutoNav::set_pose(const Pose& p) {
  pose_ = p;
  flown_ = 0.0;
  crashed_ = false;
  path_.assign(1, {p.x, p.y});
  render(pose_, obs_.features);
}

void AutoNav::reset(Rng& rng) {
  Pose p = plan_.start;
  if (cfg_.start_jitter > 0.0 || cfg_.start_yaw_jitter > 0.0) {
    // Redraw a jittered start that keeps its distance from the walls (at most 16 tries).
    for (int tries = 0; tries < 16; ++tries) {
      Pose q = plan_.start;
      q.x += rng.uniform(-cfg_.start_jitter, cfg_.start_jitter);
      q.y += rng.uniform(-cfg_.start_jitter, cfg_.start_jitter);
      q.yaw += rng.uniform(-cfg_.start_yaw_jitter, cfg_.start_yaw_jitter) * kDeg;
      if (min_wall_distance(plan_, q.x, q.y) >= kStartClearance) {
        p = q;
        break;
      }
    }
  }
  set_pose(p);
}

StepResult AutoNav::step(int action, Rng& rng) {
  double pitch = 0, dyaw = 0;
  action_angles(action, pitch, dyaw);
  if (cfg_.action_noise) {
    pitch += rng.uniform(-1.0 / 6.0, 1.0 / 6.0) * kActionFovV / 5.0 * kDeg;
    dyaw += rng.uniform(-1.0 / 6.0, 1.0 / 6.0) * kActionFovH / 5.0 * kDeg;
  }
  Pose n = pose_;
  n.yaw = pose_.yaw - dyaw;  // positive yaw change turns right (clockwise)
  n.x += cfg_.step * std::cos(n.yaw);
  n.y += cfg_.step * std::sin(n.yaw);
  n.z -= cfg_.step * std::sin(pitch);  // nose down descends
  StepResult r;
  const bool hit = touches_wall(pose_.x, pose_.y, n.x, n.y) || n.z < plan_.floor + cfg_.radius ||
                   n.z > plan_.ceiling - cfg_.radius;
  if (!hit) {
    pose_ = n;
    path_.push_back({n.x, n.y});
    render(pose_, obs_.features);
  }
  const double c =
      hit ? 0.0 : center_clearance(obs_.features, cfg_.image_width, cfg_.image_height, cfg_.window);
  if (hit || c < cfg_.crash_threshold) {
    crashed_ = true;
    r.done = true;
    r.reward = objective_ == Objective::kNormal ? -1.0 : 1.0;
    return r;
  }
  flown_ += cfg_.step;
  r.reward = objective_ == Objective::kNormal ? c : -c;
  return r;
}

std::unique_ptr<Environment> AutoNav::clone() const { return std::make_unique<AutoNav>(*this); }

}  // namespace fedrl
