#include "experiments/worker_client.hpp"

#include <fmt/core.h>

#include <cstdlib>
#include <iostream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "engine/input_error.hpp"
#include "engine/process.hpp"

namespace fedrl {

namespace {

// A request: NUL-separated fields: mode ("row" or "twin"), scenario file, the output folder (row)
// or the twin's configuration digest (twin), then the overrides.
std::string request(const std::string& mode, const std::string& scenario, const std::string& dir,
                    const std::vector<std::string>& overrides) {
  std::string r = mode + '\0' + scenario + '\0' + dir;
  for (const auto& o : overrides) r += '\0' + o;
  return r;
}

std::string ask_worker(const std::string& req, const std::string& what) {
  const std::string exe = executable_path();
  if (exe.empty()) throw std::runtime_error("cannot find the fedrl executable to run " + what);
  std::fflush(nullptr);
  const ProcessResult r = run_process({exe, "worker"}, req);
  if (r.exit_code == 2)
    throw InputError("the worker process of " + what + " refused it (its message is above)");
  if (r.exit_code != 0)
    throw std::runtime_error("the worker process of " + what + " failed (exit code " +
                             std::to_string(r.exit_code) + "; its message is above)");
  return r.out;
}

}  // namespace

bool needs_own_process(const Scenario& s) { return s.network.model == "simgrid"; }

RunResult run_twin_in_worker(const Scenario& s) {
  // The twin's configuration digest goes along: the worker checks that it rebuilt that scenario.
  const std::string out = ask_worker(
      request("twin", s.params.file(), config_hash(s.honest_twin().params), s.params.overrides()),
      "the honest twin of " + s.params.file());
  RunResult r;
  std::istringstream in(out);
  std::string key, value;
  int fields = 0;
  while (in >> key >> value) {
    const double v = std::strtod(value.c_str(), nullptr);
    if (key == "win_ratio") r.win_ratio = v, ++fields;
    if (key == "eval_return") r.eval_return = v, ++fields;
    if (key == "wall_seconds") r.wall_seconds = v, ++fields;
    if (key == "mean_safe_flight") {
      if (value != "none") r.mean_safe_flight = v;
      ++fields;
    }
  }
  if (fields != 4) throw std::runtime_error("unexpected answer from a worker process: " + out);
  return r;
}

void run_sweep_run_in_worker(const std::string& scenario, const std::vector<std::string>& overrides,
                             const std::string& dir) {
  ask_worker(request("row", scenario, dir, overrides), "the run in " + dir);
}

}  // namespace fedrl
