// The scenario's keys, in one table: the scenario's own (run, federation, coma, env.kind and
// env.max_steps, learner, timing, adversary, defense) and those every layer and component
// declares where it lives (network/network_params.cpp, the tasks in envs/, the policies in
// agents/policies.cpp, the strategies, aggregators, attacks and detectors in federation/).
// `fedrl explain` prints the table (docs/scenarios.md is its --markdown form).
#pragma once

#include <memory>
#include <string>

#include "engine/params.hpp"

namespace fedrl {

const std::shared_ptr<const ParamTable>& scenario_table();
// Rebuilds the table after a component was added at run time (add_aggregator, ...: its name becomes
// an accepted value). ParamSets made before keep the table they were made with.
void refresh_scenario_table();
const ParamSpecs& param_specs();  // scenario_table()->specs(), in reference order
const ParamSpec* find_spec(const std::string& key);
// Every key at its default.
ParamSet default_params();
// A scenario file's values (throws InputError), or a scenario given as text.
ParamSet read_params(const std::string& path);
ParamSet params_from_string(const std::string& toml_text, const std::string& file);

// The reference printed by `fedrl explain`, and as Markdown (docs/scenarios.md).
std::string explain_params();
std::string explain_params_markdown();

}  // namespace fedrl
