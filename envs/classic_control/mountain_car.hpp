// MountainCar-v0 (SPEC section 12): a port of Gymnasium's classic_control/mountain_car.py
// (MountainCarEnv, goal_velocity = 0) that reproduces its float64 trajectories bit for bit. An
// underpowered car in a valley of height sin(3 position) must rock back and forth to reach the
// flag on the right hill. Units are Gymnasium's: position in its own length unit, time in steps
// (velocity in length units per step, force and gravity in length units per step^2).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "envs/classic_control/control_env.hpp"
#include "envs/environment.hpp"

namespace fedrl {

// The physical constants a scenario may set per agent, with Gymnasium's defaults. Each must be
// finite and >= 0; the dynamics are defined for any such value (the speed is clipped). The task
// needs momentum only while force < gravity (the largest slope acceleration is gravity).
struct MountainCarConfig {
  double force = 0.001;         // velocity change per step at full throttle (actions 0, 2: -, +)
  double gravity = 0.0025;      // scale of the slope term: -gravity cos(3 position) per step
  int max_episode_steps = 200;  // the time limit (MountainCar-v0's TimeLimit), >= 1

  // Fixed, as in Gymnasium.
  static constexpr double kMinPosition = -1.2;  // the left wall: the car stops there
  static constexpr double kMaxPosition = 0.6;
  static constexpr double kMaxSpeed = 0.07;  // |velocity| is clipped here
  static constexpr double kGoalPosition = 0.5;
  static constexpr double kGoalVelocity = 0.0;
};

// A config's constants in the form the step uses them, computed once: the throttle term
// (action - 1) * force of each action and the negated gravity. A config out of its documented
// ranges fails an internal check.
struct MountainCarModel {
  explicit MountainCarModel(const MountainCarConfig& c = {});
  MountainCarConfig config;
  std::array<double, 3> throttle;  // (action - 1) * force
  double neg_gravity;              // -gravity
};

// Gymnasium's self.state, in its order.
struct MountainCarState {
  double position = 0.0;  // in [-1.2, 0.6] after a step
  double velocity = 0.0;  // in [-0.07, 0.07] after a step
};

constexpr int kMountainCarObsSize = 2;
using MountainCarObs = std::array<float, kMountainCarObsSize>;

struct MountainCarStep {
  MountainCarState state;  // after the step
  MountainCarObs obs;      // the float32 rounding of state
  double reward;           // -1.0 on every step
  bool terminated;         // mountain_car_terminated(state): the goal
};

// One step from s with action 0 (push left), 1 (none) or 2 (push right) (checked): velocity +=
// throttle + cos(3 position) (-gravity), clipped; position += velocity, clipped; at the left
// wall a leftward velocity becomes 0. Pure.
MountainCarStep mountain_car_step(const MountainCarModel& model, const MountainCarState& s,
                                  int action);
// position >= 0.5 and velocity >= 0.
bool mountain_car_terminated(const MountainCarState& s);
// The observation of s: each component rounded to float32.
MountainCarObs mountain_car_observe(const MountainCarState& s);
// Gymnasium's start distribution: position uniform in [-0.6, -0.4), velocity 0.
MountainCarState mountain_car_start(Rng& rng);

// The Environment: observation {position, velocity} as float32 features; truncated when the step
// count reaches max_episode_steps (also when that step reaches the goal, as Gymnasium's
// TimeLimit does); win = terminated (the goal). Objective::kOpposite pays +1.0 per step.
// Stepping after done, or before the first reset or set_state, fails an internal check.
struct MountainCarDynamics {
  using Config = MountainCarConfig;
  using Model = MountainCarModel;
  using State = MountainCarState;
  static constexpr const char* kName = "mountain_car";
  static constexpr int kObsSize = kMountainCarObsSize;
  static constexpr int kActions = 3;
  static constexpr int kActionDim = 0;  // discrete
  static constexpr double kActionLow = 0.0, kActionHigh = 0.0;
  static constexpr bool kWins = true;
  static MountainCarStep step(const Model& m, const State& s, int a) {
    return mountain_car_step(m, s, a);
  }
  static MountainCarObs observe(const State& s) { return mountain_car_observe(s); }
  static State start(Rng& rng) { return mountain_car_start(rng); }
  static bool terminated(const MountainCarStep& r) { return r.terminated; }
};
using MountainCar = ControlEnv<MountainCarDynamics>;

}  // namespace fedrl
