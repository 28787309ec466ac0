#include "envs/task.hpp"

#include <fmt/core.h>

#include <cstdlib>
#include <filesystem>
#include <limits>

#include "engine/distribution.hpp"
#include "engine/process.hpp"
#include "engine/rng.hpp"

#ifndef FEDRL_SOURCE_DIR
#define FEDRL_SOURCE_DIR "."
#endif

namespace fedrl {

std::unique_ptr<Task> make_gridworld_task(const TaskConfig& cfg);
std::unique_ptr<Task> make_autonav_task(const TaskConfig& cfg);
std::unique_ptr<Task> make_cartpole_task(const TaskConfig& cfg);
std::unique_ptr<Task> make_acrobot_task(const TaskConfig& cfg);
std::unique_ptr<Task> make_mountain_car_task(const TaskConfig& cfg);
std::unique_ptr<Task> make_pendulum_task(const TaskConfig& cfg);
ParamSpecs gridworld_params();
ParamSpecs autonav_params();
ParamSpecs cartpole_params();
ParamSpecs acrobot_params();
ParamSpecs mountain_car_params();
ParamSpecs pendulum_params();

namespace {
// The compiled-in components, then those added at run time (add_task).
Registry<Task, TaskConfig>& task_table() {
  static Registry<Task, TaskConfig> table = {
      {"gridworld", make_gridworld_task, "SPEC 5: 10x10 mazes, SONAR states, 4 actions",
       gridworld_params},
      {"autonav", make_autonav_task,
       "SPEC 6: a drone in an indoor floor plan, depth images, 25 actions (keys autonav.*)",
       autonav_params},
      {"cartpole", make_cartpole_task,
       "Gymnasium's CartPole-v1: 2 actions, 4 float32 observations, 500 steps (keys cartpole.*)",
       cartpole_params},
      {"acrobot", make_acrobot_task,
       "Gymnasium's Acrobot-v1 (book dynamics, RK4): 3 torques, 6 observations, 500 steps "
       "(keys acrobot.*)",
       acrobot_params},
      {"mountain_car", make_mountain_car_task,
       "Gymnasium's MountainCar-v0: 3 actions, 2 observations, 200 steps (keys mountain_car.*)",
       mountain_car_params},
      {"pendulum", make_pendulum_task,
       "Gymnasium's Pendulum-v1: a continuous torque in [-2, 2], 3 observations, 200 steps "
       "(keys pendulum.*)",
       pendulum_params},
  };
  return table;
}
}  // namespace

const std::vector<TaskEntry>& task_registry() { return task_table().entries(); }

void add_task(TaskEntry e) { task_table().add(std::move(e)); }

std::unique_ptr<Task> make_task(const std::string& kind, const TaskConfig& cfg) {
  return make_registered(task_registry(), kind, cfg);
}

std::vector<std::string> task_names() { return registered_names(task_registry()); }

std::string data_root() {
  const char* env = std::getenv("FEDRL_DATA");
  if (env != nullptr && *env != '\0') return env;
  // An installed fedrl (PREFIX/bin/fedrl) has its data in PREFIX/share/fedrl.
  static const std::string installed = [] {
    const std::string dir = executable_dir();
    const std::string share = dir + "/../share/fedrl";
    return !dir.empty() && std::filesystem::is_directory(share + "/scenarios") ? share : "";
  }();
  return installed.empty() ? std::string(FEDRL_SOURCE_DIR) : installed;
}

std::vector<double> per_agent_constants(const ParamSet& p, const std::string& key, int n,
                                        std::uint64_t seed, double lo, bool lo_open, double hi) {
  const auto n_agents = static_cast<std::size_t>(n);
  const std::vector<std::string> entries =
      per_entity(p, key, p.get_string_list(key), n_agents, "agent");
  const std::string range = fmt::format("{}{}, {}]", lo_open ? "(" : "[", lo, hi);
  std::vector<double> out;
  for (std::size_t i = 0; i < n_agents; ++i) {
    const std::optional<Dist> d = parse_dist(entries[i]);
    if (!d)
      p.fail(key,
             "a number >= 0 or a distribution (uniform(a,b), normal(m,sd), lognormal(mu,sigma), "
             "exp(mean))",
             "\"" + entries[i] + "\"");
    const double a = d->min_value(), b = d->max_value();
    if (!(lo_open ? a > lo : a >= lo) || !(b <= hi))
      p.fail(key, "values in " + range + " (every value the distribution can draw)",
             fmt::format("\"{}\", which draws values in [{}, {}]", entries[i], a, b));
    Rng rng = Rng::stream(seed, i, "task:" + key);
    out.push_back(d->draw(rng));
  }
  return out;
}

ParamSpec per_agent_spec(const std::string& key, const std::string& def, const std::string& unit,
                         const std::string& doc) {
  ParamSpec s = make_spec(key, ParamType::kStringList, std::vector<std::string>{def}, unit,
                          doc +
                              "; per agent (1 value: all), each a number or a distribution "
                              "drawn for that agent");
  s.numbers_as_text = true;
  return s;
}

std::string resolve_data_file(const ParamSet& p, const std::string& entry,
                              const std::string& shipped_dir) {
  const bool is_path = entry.find('/') != std::string::npos ||
                       (entry.size() > 4 && entry.substr(entry.size() - 4) == ".txt");
  if (!is_path) return data_root() + "/" + shipped_dir + "/" + entry + ".txt";
  return p.resolve_path(entry);
}

}  // namespace fedrl
