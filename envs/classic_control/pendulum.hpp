// Pendulum-v1 (SPEC section 12): a port of Gymnasium's classic_control/pendulum.py
// (PendulumEnv) that reproduces its float64 trajectories bit for bit. A pendulum on a motorised
// pivot must be swung up and held upright; one continuous action, the torque.
// Units: metres, seconds, radians, kilograms, newton metres; theta = 0 is upright.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "envs/classic_control/control_env.hpp"
#include "envs/environment.hpp"

namespace fedrl {

// The physical constants a scenario may set per agent, with Gymnasium's defaults (Pendulum-v1:
// g = 10, not 9.8). Each must be finite: g >= 0, m > 0, l > 0 (both are divisors).
struct PendulumConfig {
  double g = 10.0;              // gravitational acceleration, m/s^2
  double m = 1.0;               // mass, kg
  double l = 1.0;               // length, m
  int max_episode_steps = 200;  // the time limit (Pendulum-v1's TimeLimit), >= 1

  // Fixed, as in Gymnasium.
  static constexpr double kMaxSpeed = 8.0;   // rad/s, |theta_dot| is clipped here
  static constexpr double kMaxTorque = 2.0;  // N m, the torque is clipped to [-2, 2]
  static constexpr double kDt = 0.05;        // s, one semi-implicit Euler step
};

// A config's constants in the form the step uses them, computed once in Gymnasium's order:
// 3 g / (2 l) and 3.0 / (m l^2). A config out of its documented ranges fails an internal check.
struct PendulumModel {
  explicit PendulumModel(const PendulumConfig& c = {});
  PendulumConfig config;
  double gravity_coeff;  // 3 g / (2 l), 1/s^2
  double torque_coeff;   // 3 / (m l^2), 1/(kg m^2)
};

// Gymnasium's self.state, in its order.
struct PendulumState {
  double theta = 0.0;      // rad, never wrapped (it grows past +-pi)
  double theta_dot = 0.0;  // rad/s, in [-8, 8] after a step
};

constexpr int kPendulumObsSize = 3;
// cos theta, sin theta, theta_dot.
using PendulumObs = std::array<float, kPendulumObsSize>;

struct PendulumStep {
  PendulumState state;  // after the step
  PendulumObs obs;      // pendulum_observe(state)
  // -(angle_normalize(theta)^2 + 0.1 theta_dot^2 + 0.001 u^2) of the state before the step and
  // the clipped torque u; in [-16.2736044, 0].
  double reward;
};

// One step from s with torque u (N m), clipped to [-2, 2] first; theta_dot is clipped to
// [-8, 8] before it advances theta. Never terminates. Pure.
PendulumStep pendulum_step(const PendulumModel& model, const PendulumState& s, double u);
// Gymnasium's angle_normalize: ((x + pi) mod 2 pi) - pi, the modulo taking the divisor's sign.
double pendulum_angle_normalize(double x);
// The observation of s, each value computed in double and rounded to float32.
PendulumObs pendulum_observe(const PendulumState& s);
// Gymnasium's start distribution: theta uniform in [-pi, pi), then theta_dot uniform in [-1, 1).
PendulumState pendulum_start(Rng& rng);

// The Environment: continuous (num_actions() = 0, one action component in [-2, 2]);
// observation pendulum_observe(state) as float32 features; never terminates, truncated when the
// step count reaches max_episode_steps; win is always false. Objective::kOpposite pays the
// negated reward. step(int) fails an internal check, as does stepping after done or before the
// first reset or set_state, and a NaN torque.
struct PendulumDynamics {
  using Config = PendulumConfig;
  using Model = PendulumModel;
  using State = PendulumState;
  static constexpr const char* kName = "pendulum";
  static constexpr int kObsSize = kPendulumObsSize;
  static constexpr int kActions = 0;
  static constexpr int kActionDim = 1;
  static constexpr double kActionLow = -PendulumConfig::kMaxTorque;
  static constexpr double kActionHigh = PendulumConfig::kMaxTorque;
  static constexpr bool kWins = false;
  static PendulumStep step(const Model& m, const State& s, double a) {
    return pendulum_step(m, s, a);
  }
  static PendulumObs observe(const State& s) { return pendulum_observe(s); }
  static State start(Rng& rng) { return pendulum_start(rng); }
  static bool terminated(const PendulumStep&) { return false; }  // it never terminates
};
using Pendulum = ControlEnv<PendulumDynamics>;

}  // namespace fedrl
