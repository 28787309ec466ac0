// What an agent needs of an environment (an MDP): the interface every task implements. The tasks
// live in envs/ (gridworld/, autonav/, classic_control/), each built from its own spec.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace fedrl {

class Rng;

// A discrete state (tabular policies) and/or a feature vector or tensor (neural policies),
// row-major.
struct Observation {
  int index = -1;
  std::vector<float> features;
};

struct StepResult {
  double reward = 0.0;
  bool done = false;       // the episode ended: terminated, or truncated by the task's time limit
  bool win = false;        // the episode ended in success (GridWorld, MountainCar: the goal)
  bool truncated = false;  // it ended by the task's time limit (not a terminal state, no failure)
};

// How the environment pays: its own objective, or the OppositeGoal adversary's (for tasks without
// a goal to invert: the reward negated).
enum class Objective { kNormal, kOpposite };

class Environment {
 public:
  virtual ~Environment() = default;
  virtual std::string name() const = 0;
  // Discrete actions: their number. 0 for a continuous action space (then action_dim() > 0).
  virtual int num_actions() const = 0;
  // Continuous actions: the dimension and the bounds of each component (0 if discrete).
  virtual int action_dim() const { return 0; }
  virtual double action_low(int /*d*/) const { return 0.0; }
  virtual double action_high(int /*d*/) const { return 0.0; }
  // Number of discrete states for tabular policies; 0 if observations are features only.
  virtual int num_states() const = 0;
  // Shape of Observation::features (e.g. {4} or {channels, height, width}); empty if none.
  virtual std::vector<int> feature_shape() const { return {}; }

  virtual void reset(Rng& rng) = 0;
  virtual const Observation& observation() const = 0;
  // A discrete action in [0, num_actions()).
  virtual StepResult step(int action, Rng& rng) = 0;
  // A continuous action: action_dim() values (the task clips them to its bounds, as Gymnasium's
  // tasks do). Only for continuous tasks.
  virtual StepResult step_continuous(const double* action, Rng& rng);
  virtual void set_objective(Objective o) = 0;
  // A task-specific measure of the episode so far (AutoNav: metres flown); 0 if none.
  virtual double progress() const { return 0.0; }
  virtual std::unique_ptr<Environment> clone() const = 0;
};

}  // namespace fedrl
