#include "network/simgrid_module.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <mutex>

#include "engine/input_error.hpp"
#include "engine/process.hpp"
#include "network/network_model.hpp"
#include "network/network_spec.hpp"

namespace fedrl {

std::vector<std::string> simgrid_module_candidates() {
  const char* env = std::getenv(kSimgridModuleEnv);
  if (env != nullptr && *env != '\0') return {env};
  return helper_candidates(kSimgridModuleFile);
}

namespace {

SimgridCreateFn load_module() {
  static std::mutex mu;
  static SimgridCreateFn create = nullptr;
  std::lock_guard<std::mutex> lock(mu);
  if (create != nullptr) return create;
  const std::vector<std::string> where = simgrid_module_candidates();
  std::string looked;
  for (const std::string& path : where) {
    looked += (looked.empty() ? "" : ", ") + path;
    if (access(path.c_str(), F_OK) != 0) continue;
    // Never closed: SimGrid cannot be unloaded once its engine exists.
    void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) {
      const char* e = dlerror();
      throw InputError("network.model: expected a loadable SimGrid module for \"simgrid\", found " +
                       path + " that cannot be loaded (" + (e ? e : "unknown error") + ")");
    }
    auto* fn = reinterpret_cast<SimgridCreateFn>(dlsym(h, kSimgridCreateSymbol));
    if (fn == nullptr)
      throw InputError("network.model: expected a SimGrid module for \"simgrid\", found " + path +
                       " without " + kSimgridCreateSymbol);
    create = fn;
    return create;
  }
  throw InputError(std::string("network.model: expected the SimGrid module ") + kSimgridModuleFile +
                   " for \"simgrid\", found none (looked in: " + looked + "; set " +
                   kSimgridModuleEnv + " to its path)");
}

}  // namespace

std::unique_ptr<NetworkModel> make_simgrid_network(const NetworkSpec& spec, int n_agents,
                                                   std::uint64_t seed) {
  SimgridCreateFn create = load_module();
  NetworkModel* m = create(kSimgridModuleAbi, spec, n_agents, seed);
  if (m == nullptr)
    throw InputError(
        "network.model: expected a SimGrid module built with this fedrl, found one "
        "of another version (rebuild fedrl)");
  return std::unique_ptr<NetworkModel>(m);
}

}  // namespace fedrl
