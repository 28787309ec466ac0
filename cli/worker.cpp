// `fedrl worker`: a process of its own for one run (experiments/worker_client.hpp), started by
// fedrl itself; it reads its request on standard input.
#include "cli/worker.hpp"

#include <fmt/core.h>

#include <iostream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/process.hpp"
#include "experiments/runner.hpp"
#include "experiments/sweep.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

namespace {
std::string exact(double v) { return fmt::format("{:a}", v); }
}  // namespace

int worker_main() {
  tie_to_parent();  // a parent killed with kill -9 leaves no worker (and no twin of one) running
  const std::string in(std::istreambuf_iterator<char>(std::cin), {});
  std::vector<std::string> f;
  std::size_t at = 0;
  for (;;) {
    const std::size_t nul = in.find('\0', at);
    f.push_back(in.substr(at, nul == std::string::npos ? std::string::npos : nul - at));
    if (nul == std::string::npos) break;
    at = nul + 1;
  }
  if (f.size() < 3 || (f[0] != "twin" && f[0] != "row"))
    throw std::runtime_error(
        "fedrl worker: expected a request on standard input (it is started "
        "by fedrl itself)");
  const std::vector<std::string> overrides(f.begin() + 3, f.end());
  if (f[0] == "row") {
    sweep_run_to_dir(f[1], overrides, f[2]);
    return 0;
  }
  const Scenario twin = load_scenario(f[1], overrides).honest_twin();
  if (config_hash(twin.params) != f[2])
    throw std::runtime_error("fedrl worker: the scenario rebuilt from " + f[1] +
                             " and its overrides is not the one asked for");
  const RunResult r = run_once(twin);
  fmt::print("win_ratio {}\neval_return {}\nmean_safe_flight {}\nwall_seconds {}\n",
             exact(r.win_ratio), exact(r.eval_return),
             r.mean_safe_flight ? exact(*r.mean_safe_flight) : "none", exact(r.wall_seconds));
  return 0;
}

}  // namespace fedrl
