// DIR/trajectories.svg of an AutoNav run: each agent's floor plan (walls in black, the start
// as a dot) with the horizontal paths of its evaluation episodes drawn over it.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "envs/autonav/autonav.hpp"

namespace fedrl {

using Path2 = std::vector<std::pair<double, double>>;  // (x, y), m

struct TrajectoryPanel {
  std::string title;  // e.g. "agent 0 indoor_twist, honest, MSF 12.3 m"
  const FloorPlan* plan = nullptr;
  std::vector<Path2> paths;
};

// One panel per entry, side by side; 20 pixels per metre.
std::string trajectories_svg(const std::vector<TrajectoryPanel>& panels);

}  // namespace fedrl
