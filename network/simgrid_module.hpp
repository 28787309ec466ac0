// The simgrid network lives in a module (libfedrl_simgrid.so) that only it links SimGrid into;
// fedrl loads it (dlopen) the first time a scenario asks for network.model = "simgrid", so a run
// that does not use SimGrid never pays for SimGrid's and ns-3's start-up. network/README.md says
// where it is looked for.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fedrl {

class NetworkModel;
struct NetworkSpec;

// The module's file name, and the environment variable that names its path instead of the search.
inline constexpr const char* kSimgridModuleFile = "libfedrl_simgrid.so";
inline constexpr const char* kSimgridModuleEnv = "FEDRL_SIMGRID_MODULE";

// Where the module is looked for, in order: $FEDRL_SIMGRID_MODULE alone if set; else next to the
// executable, then ../lib/fedrl/ from it (a relocated install), then the install prefix's
// lib/fedrl/.
std::vector<std::string> simgrid_module_candidates();

// Loads the module (once per process) and builds its network. Throws InputError naming the key and
// every place it looked if the module is missing or cannot be loaded (and the module's own
// InputErrors: a bad platform file, a second simgrid network in one process).
std::unique_ptr<NetworkModel> make_simgrid_network(const NetworkSpec& spec, int n_agents,
                                                   std::uint64_t seed);

// The module's entry point (C linkage, looked up by name); abi must be kSimgridModuleAbi.
inline constexpr int kSimgridModuleAbi = 2;
using SimgridCreateFn = NetworkModel* (*)(int abi, const NetworkSpec& spec, int n_agents,
                                          std::uint64_t seed);
inline constexpr const char* kSimgridCreateSymbol = "fedrl_simgrid_network_create";

}  // namespace fedrl
