// The environment and policy registry: builds agent i's environment and a matching policy from
// a scenario, by the environment kind the scenario names.
#pragma once

#include <memory>

#include "agents/environment.hpp"
#include "agents/policy.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

std::unique_ptr<Environment> make_environment(const Scenario& s, int agent);
// The policy holds the scenario's initial parameters (identical for every agent): tabular
// federation.init_value everywhere, the CNN its seeded initialisation.
std::unique_ptr<Policy> make_policy(const Scenario& s, const Environment& env);

}  // namespace fedrl
