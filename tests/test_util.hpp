// Helpers shared by the unit tests.
#pragma once

#include <string>
#include <vector>

#include "scenarios/input_error.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl::test {

// A scenario from TOML text plus overrides (as `fedrl run --set` would apply them).
inline Scenario scenario_from(const std::string& toml, const std::vector<std::string>& sets = {}) {
  ParamSet p = ParamSet::from_string(toml, "test.toml");
  for (const auto& s : sets) p.apply_override(s);
  return build_scenario(p);
}

// The InputError message of loading `toml` with `sets`, or "" if it loads.
inline std::string load_error(const std::string& toml, const std::vector<std::string>& sets = {}) {
  try {
    scenario_from(toml, sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace fedrl::test
