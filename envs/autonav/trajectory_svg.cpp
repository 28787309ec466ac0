#include "envs/autonav/trajectory_svg.hpp"

#include <fmt/core.h>

#include <algorithm>

namespace fedrl {
namespace {
constexpr double kScale = 20.0;  // pixels per metre
constexpr double kMargin = 30.0;
const char* const kColours[] = {"#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}
}  // namespace

std::string trajectories_svg(const std::vector<TrajectoryPanel>& panels) {
  std::string body;
  double x_off = 0.0, height = 0.0;
  for (const auto& p : panels) {
    const FloorPlan& f = *p.plan;
    const double w = (f.max_x - f.min_x) * kScale, h = (f.max_y - f.min_y) * kScale;
    // Map world (x, y) to panel pixels, y up.
    auto px = [&](double x) { return x_off + kMargin + (x - f.min_x) * kScale; };
    auto py = [&](double y) { return kMargin + (f.max_y - y) * kScale; };
    body += fmt::format("<text x=\"{:.1f}\" y=\"18\" font-size=\"13\">{}</text>\n", px(f.min_x),
                        esc(p.title));
    for (const auto& s : f.walls) {
      body += fmt::format(
          "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"black\" "
          "stroke-width=\"2\"/>\n",
          px(s.x1), py(s.y1), px(s.x2), py(s.y2));
    }
    for (std::size_t k = 0; k < p.paths.size(); ++k) {
      if (p.paths[k].empty()) continue;
      body += "<polyline fill=\"none\" stroke-width=\"1.5\" stroke-opacity=\"0.8\" stroke=\"";
      body += kColours[k % (sizeof kColours / sizeof kColours[0])];
      body += "\" points=\"";
      for (const auto& [x, y] : p.paths[k]) body += fmt::format("{:.1f},{:.1f} ", px(x), py(y));
      body += "\"/>\n";
      const auto& e = p.paths[k].back();
      body +=
          fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>\n", px(e.first),
                      py(e.second), kColours[k % (sizeof kColours / sizeof kColours[0])]);
    }
    body += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"5\" fill=\"black\"/>\n",
                        px(f.start.x), py(f.start.y));
    x_off += w + 2 * kMargin;
    height = std::max(height, h + 2 * kMargin);
  }
  return fmt::format(
             "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\">\n"
             "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
             x_off, height) +
         body + "</svg>\n";
}

}  // namespace fedrl
