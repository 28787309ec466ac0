// A task: a family of environments (env.kind: gridworld, autonav, ...), a component registered by
// the name a scenario uses. It declares its own scenario keys (its registry entry's `params`) and
// is built from the scenario's values once per run: it reads and checks its data (mazes, floor
// plans, physical constants) and then builds each agent's environment. What a task reports beyond
// returns and wins comes through this interface, never through the runner knowing the task:
// a progress metric (the mean of Environment::progress() over evaluation episodes) and a sketch
// of the evaluation episodes (a file beside the run's outputs).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/params.hpp"
#include "engine/registry.hpp"
#include "envs/environment.hpp"

namespace fedrl {

struct TaskConfig {
  ParamSet params;  // the scenario's values (the task reads its own keys)
  int n_agents = 1;
  std::uint64_t seed = 1;  // the run's root seed (constants drawn per agent)
};

// What a task draws of each agent's evaluation episodes (AutoNav: the flight paths over the floor
// plan), one panel per agent, into one file. Its caller gives one agent's episodes, then that
// agent's agent_done(), agent after agent.
class EvaluationSketch {
 public:
  virtual ~EvaluationSketch() = default;
  // After evaluation episode `episode` (from 0) of agent `agent`, run in `env`.
  virtual void episode(int agent, const Environment& env, int episode) = 0;
  // Agent `agent`'s evaluation is over: its role ("honest", "adversary:<attack>") and its progress
  // metric over the evaluation episodes.
  virtual void agent_done(int agent, const std::string& role, double metric) = 0;
  virtual std::string file_name() const = 0;  // e.g. "trajectories.svg"
  virtual std::string render() const = 0;
};

class Task {
 public:
  virtual ~Task() = default;
  // Agent i's environment (i in [0, n_agents)).
  virtual std::unique_ptr<Environment> make(int agent) const = 0;
  // The step cap of an episode when env.max_steps is 0: the task's own time limit (CartPole-v1:
  // 500), or its customary cap (GridWorld: 100).
  virtual int max_steps() const = 0;
  // The name under which the mean of Environment::progress() over an agent's evaluation episodes
  // is reported (AutoNav: "mean_safe_flight", metres), and p_sa computed from it instead of the
  // win ratio; empty: the task has none.
  virtual std::string progress_metric() const { return ""; }
  // The worst return an episode can have (CartPole: 0; Acrobot, MountainCar: -steps; Pendulum:
  // -16.2736044 per step), for a task whose result is its return rather than a win ratio: then
  // p_sa = 1 - (R_adv - worst) / (R_no-adv - worst), R the honest agents' mean evaluation return.
  // nullopt: p_sa from the win ratio (or the progress metric).
  virtual std::optional<double> worst_return() const { return std::nullopt; }
  // A new sketch of the evaluation episodes; null: the task draws nothing.
  virtual std::unique_ptr<EvaluationSketch> sketch() const { return nullptr; }
};

// The registry (the table is in task.cpp; each task's file defines its factory and keys).
using TaskEntry = RegistryEntry<Task, TaskConfig>;
const std::vector<TaskEntry>& task_registry();
// Adds a component defined at run time (a built-in name is refused: engine/registry.hpp).
void add_task(TaskEntry e);
std::unique_ptr<Task> make_task(const std::string& kind, const TaskConfig& cfg);  // null if unknown
std::vector<std::string> task_names();

// Where shipped data (mazes, floor plans, scenarios) is found: $FEDRL_DATA if set, else
// PREFIX/share/fedrl for an installed PREFIX/bin/fedrl, else the source tree.
std::string data_root();
// The values of a per-agent constant `key` (a string list of 1 or n entries, each a number or a
// distribution, engine/distribution.hpp), agent i's drawn from the stream (seed, i, "task:KEY"),
// so that adding an agent changes no other's. Every value a distribution can draw must lie in
// [lo, hi] (lo excluded if `lo_open`): else InputError naming the key.
std::vector<double> per_agent_constants(const ParamSet& p, const std::string& key, int n,
                                        std::uint64_t seed, double lo, bool lo_open, double hi);
// The declaration of such a key: one value for every agent by default.
ParamSpec per_agent_spec(const std::string& key, const std::string& def, const std::string& unit,
                         const std::string& doc);

// A data file named by key `key`: a shipped name ("maze03": shipped_dir/maze03.txt under
// data_root()), or a path relative to the scenario file's directory, or absolute.
std::string resolve_data_file(const ParamSet& p, const std::string& entry,
                              const std::string& shipped_dir);

}  // namespace fedrl
