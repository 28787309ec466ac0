// What an agent needs of an environment (an MDP). Concrete environments live in scenarios/
// (gridworld/, autonav/) and are registered by name there.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace fedrl {

class Rng;

// A discrete state (tabular policies) and/or a feature tensor (neural policies), row-major.
struct Observation {
  int index = -1;
  std::vector<float> features;
};

struct StepResult {
  double reward = 0.0;
  bool done = false;
  bool win = false;  // the episode ended in success (GridWorld: the goal)
};

// How the environment pays: its own objective, or the OppositeGoal adversary's.
enum class Objective { kNormal, kOpposite };

class Environment {
 public:
  virtual ~Environment() = default;
  virtual std::string name() const = 0;
  virtual int num_actions() const = 0;
  // Number of discrete states for tabular policies; 0 if observations are features only.
  virtual int num_states() const = 0;
  // Shape of Observation::features (e.g. {channels, height, width}); empty if none.
  virtual std::vector<int> feature_shape() const { return {}; }

  virtual void reset(Rng& rng) = 0;
  virtual const Observation& observation() const = 0;
  virtual StepResult step(int action, Rng& rng) = 0;
  virtual void set_objective(Objective o) = 0;
  // A task-specific measure of the episode so far (AutoNav: metres flown); 0 if none.
  virtual double progress() const { return 0.0; }
  virtual std::unique_ptr<Environment> clone() const = 0;
};

}  // namespace fedrl
