// The gridworld task (env.kind = "gridworld", SPEC 5): one maze per agent, cycled over env.mazes;
// each listed maze is read once and shared by the agents that cycle onto it.
#include <fmt/core.h>

#include "engine/input_error.hpp"
#include "envs/gridworld/gridworld.hpp"
#include "envs/task.hpp"

namespace fedrl {
namespace {
class GridWorldTask final : public Task {
 public:
  explicit GridWorldTask(const TaskConfig& cfg) {
    const ParamSet& p = cfg.params;
    const auto& mazes = p.get_string_list("env.mazes");
    if (mazes.empty()) p.fail("env.mazes", "at least one maze", "an empty array");
    std::vector<std::shared_ptr<const Maze>> listed(mazes.size());
    for (int i = 0; i < cfg.n_agents; ++i) {
      std::shared_ptr<const Maze>& m = listed[static_cast<std::size_t>(i) % mazes.size()];
      if (m == nullptr) {
        const std::string path = resolve_data_file(
            p, mazes[static_cast<std::size_t>(i) % mazes.size()], "envs/gridworld/mazes");
        try {
          m = std::make_shared<const Maze>(load_maze(path));
        } catch (const InputError& e) {
          throw InputError(fmt::format("{}: env.mazes: {}", p.location("env.mazes"), e.what()));
        }
      }
      mazes_.push_back(m);
    }
  }
  int max_steps() const override { return 100; }
  std::unique_ptr<Environment> make(int agent) const override {
    return std::make_unique<GridWorld>(mazes_.at(static_cast<std::size_t>(agent)));
  }

 private:
  std::vector<std::shared_ptr<const Maze>> mazes_;  // per agent
};
}  // namespace

ParamSpecs gridworld_params() {
  const std::vector<std::string> mazes = {"maze00", "maze01", "maze02", "maze03",
                                          "maze04", "maze05", "maze06", "maze07",
                                          "maze08", "maze09", "maze10", "maze11"};
  return {make_spec("env.mazes", ParamType::kStringList, mazes, "",
                    "maze per agent (cycled): a shipped maze name or a path relative to the "
                    "scenario file")};
}

std::unique_ptr<Task> make_gridworld_task(const TaskConfig& cfg) {
  return std::make_unique<GridWorldTask>(cfg);
}

}  // namespace fedrl
