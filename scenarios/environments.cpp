#include "scenarios/environments.hpp"

#include "engine/check.hpp"
#include "scenarios/gridworld/gridworld.hpp"

namespace fedrl {

std::unique_ptr<Environment> make_environment(const Scenario& s, int agent) {
  FEDRL_CHECK(s.env_kind == "gridworld");
  return std::make_unique<GridWorld>(s.mazes.at(static_cast<std::size_t>(agent)));
}

std::unique_ptr<Policy> make_policy(const Scenario&, const Environment& env) {
  FEDRL_CHECK(env.num_states() > 0);
  return std::make_unique<TabularSoftmaxPolicy>(env.num_states(), env.num_actions());
}

}  // namespace fedrl
