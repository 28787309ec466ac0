#include "envs/task.hpp"

#include <cstdlib>
#include <filesystem>

#include "engine/process.hpp"

#ifndef FEDRL_SOURCE_DIR
#define FEDRL_SOURCE_DIR "."
#endif

namespace fedrl {

std::unique_ptr<Task> make_gridworld_task(const TaskConfig& cfg);
std::unique_ptr<Task> make_autonav_task(const TaskConfig& cfg);
ParamSpecs gridworld_params();
ParamSpecs autonav_params();

const std::vector<TaskEntry>& task_registry() {
  static const std::vector<TaskEntry> table = {
      {"gridworld", make_gridworld_task, "SPEC 5: 10x10 mazes, SONAR states, 4 actions",
       gridworld_params},
      {"autonav", make_autonav_task,
       "SPEC 6: a drone in an indoor floor plan, depth images, 25 actions (keys autonav.*)",
       autonav_params},
  };
  return table;
}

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

std::string resolve_data_file(const ParamSet& p, const std::string& entry,
                              const std::string& shipped_dir) {
  const bool is_path = entry.find('/') != std::string::npos ||
                       (entry.size() > 4 && entry.substr(entry.size() - 4) == ".txt");
  if (!is_path) return data_root() + "/" + shipped_dir + "/" + entry + ".txt";
  return p.resolve_path(entry);
}

}  // namespace fedrl
