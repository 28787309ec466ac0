#include "scenarios/environments.hpp"

#include "agents/cnn_policy.hpp"
#include "engine/check.hpp"
#include "scenarios/autonav/autonav.hpp"
#include "scenarios/gridworld/gridworld.hpp"

namespace fedrl {

std::unique_ptr<Environment> make_environment(const Scenario& s, int agent) {
  const auto i = static_cast<std::size_t>(agent);
  if (s.env_kind == "autonav") return std::make_unique<AutoNav>(s.floorplans.at(i), s.autonav);
  FEDRL_CHECK(s.env_kind == "gridworld");
  return std::make_unique<GridWorld>(s.mazes.at(i));
}

std::unique_ptr<Policy> make_policy(const Scenario& s, const Environment& env) {
  if (s.env_kind == "autonav") {
    FEDRL_CHECK(env.feature_shape() ==
                (std::vector<int>{s.cnn.in_channels, s.cnn.in_height, s.cnn.in_width}));
    return std::make_unique<CnnPolicy>(s.cnn);  // initialised from s.cnn.init_seed
  }
  FEDRL_CHECK(env.num_states() > 0);
  auto p = std::make_unique<TabularSoftmaxPolicy>(env.num_states(), env.num_actions());
  p->params().setConstant(s.init_value);
  return p;
}

}  // namespace fedrl
