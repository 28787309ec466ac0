// Acrobot-v1 (SPEC section 12): a port of Gymnasium's classic_control/acrobot.py (AcrobotEnv,
// book dynamics, one RK4 step per action, no torque noise) that reproduces its float64
// trajectories bit for bit. Two links hang from a fixed joint; the torque acts on the joint
// between them; the episode ends when the free end rises above the target height.
// Units: metres, seconds, radians, kilograms, newton metres; theta1 = 0 hangs straight down,
// theta2 is the second link's angle relative to the first.
#pragma once

#include <array>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "envs/classic_control/control_env.hpp"
#include "envs/environment.hpp"

namespace fedrl {

// The physical constants a scenario may set per agent, with Gymnasium's defaults. Each must be
// finite and > 0; then the mass matrix is positive definite (both moments of inertia are fixed
// at 1), so both denominators of the accelerations are positive.
//
// What follows from what, as in Gymnasium: the centres of mass lie at a fixed 0.5 m from each
// link's joint and both moments of inertia are a fixed 1 kg m^2, neither derived from a length
// or a mass. link_length_1 enters the dynamics (the second joint's position); link_length_2
// enters neither the dynamics nor the termination test (Gymnasium uses it only to draw), which
// tests the tip height of unit links, -cos(theta1) - cos(theta1 + theta2) > 1, whatever the
// lengths. link_mass_1 and link_mass_2 enter the dynamics only.
struct AcrobotConfig {
  double link_length_1 = 1.0;   // l1, m
  double link_length_2 = 1.0;   // l2, m (see above: no effect on the task)
  double link_mass_1 = 1.0;     // m1, kg
  double link_mass_2 = 1.0;     // m2, kg
  int max_episode_steps = 500;  // the time limit (Acrobot-v1's TimeLimit), >= 1

  // Fixed, as in Gymnasium's class constants.
  static constexpr double kComPos = 0.5;                    // lc1 = lc2, m
  static constexpr double kMoi = 1.0;                       // I1 = I2, kg m^2
  static constexpr double kGravity = 9.8;                   // m/s^2
  static constexpr double kDt = 0.2;                        // s, one RK4 step
  static constexpr double kMaxVel1 = 4 * std::numbers::pi;  // rad/s, |dtheta1| is clipped here
  static constexpr double kMaxVel2 = 9 * std::numbers::pi;  // rad/s, |dtheta2| likewise
  // The torque of each action, N m.
  static constexpr double kTorques[3] = {-1.0, 0.0, 1.0};
};

// A config's constants in the form the derivative uses them: each product of constants that
// Gymnasium's expressions evaluate before any state-dependent factor, computed once in the same
// order (so the bits are Gymnasium's). A config out of its documented ranges fails an internal
// check.
struct AcrobotModel {
  explicit AcrobotModel(const AcrobotConfig& c = {});
  AcrobotConfig config;
  double m1_lc1_sq;       // m1 * lc1^2
  double m2;              // m2
  double l1_sq_lc2_sq;    // l1^2 + lc2^2
  double two_l1_lc2;      // 2 l1 lc2
  double lc2_sq;          // lc2^2
  double l1_lc2;          // l1 lc2
  double m2_lc2_g;        // m2 lc2 g
  double neg_m2_l1_lc2;   // (-m2) l1 lc2
  double two_m2_l1_lc2;   // 2 m2 l1 lc2
  double m1_lc1_m2_l1_g;  // (m1 lc1 + m2 l1) g
  double m2_l1_lc2;       // m2 l1 lc2
  double m2_lc2_sq_i2;    // m2 lc2^2 + I2
};

// Gymnasium's self.state, in its order. After a step the angles lie in [-pi, pi] and the
// velocities within their bounds.
struct AcrobotState {
  double theta1 = 0.0;   // rad
  double theta2 = 0.0;   // rad
  double dtheta1 = 0.0;  // rad/s
  double dtheta2 = 0.0;  // rad/s
};

constexpr int kAcrobotObsSize = 6;
// cos theta1, sin theta1, cos theta2, sin theta2, dtheta1, dtheta2.
using AcrobotObs = std::array<float, kAcrobotObsSize>;

struct AcrobotStep {
  AcrobotState state;  // after the step: wrapped and clipped
  AcrobotObs obs;      // acrobot_observe(state)
  double reward;       // -1.0, or 0.0 on the terminating step
  bool terminated;     // acrobot_terminated(state)
};

// One RK4 step of dt = 0.2 s from s with action 0, 1 or 2 (checked), then the angles wrapped
// to [-pi, pi] and the velocities clipped. Pure.
AcrobotStep acrobot_step(const AcrobotModel& model, const AcrobotState& s, int action);
// The free end above height 1 (unit links): -cos(theta1) - cos(theta2 + theta1) > 1.
bool acrobot_terminated(const AcrobotState& s);
// The observation of s, each value computed in double and rounded to float32. (At reset
// Gymnasium evaluates cos and sin in float32 from the float32 state; that can differ from this
// by one float32 ulp, though it does not for any of the reference episodes.)
AcrobotObs acrobot_observe(const AcrobotState& s);
// Wraps an angle into [-pi, pi] as Gymnasium's wrap() does: subtracting or adding
// 2 pi = pi - (-pi) as often as needed.
double acrobot_wrap(double x);
// Gymnasium's start distribution: the four components, in order, uniform in [-0.1, 0.1) and
// rounded to float32 (so each lies in [-0.1f, 0.1f] as floats).
AcrobotState acrobot_start(Rng& rng);

// The Environment: observation acrobot_observe(state) as float32 features; truncated when the
// step count reaches max_episode_steps (also when that step terminates, as Gymnasium's
// TimeLimit does); win = terminated (the tip reached the target height). Objective::kOpposite
// pays +1.0 per step and 0.0 on the terminating one. Stepping after done, or before the first
// reset or set_state, fails an internal check.
struct AcrobotDynamics {
  using Config = AcrobotConfig;
  using Model = AcrobotModel;
  using State = AcrobotState;
  static constexpr const char* kName = "acrobot";
  static constexpr int kObsSize = kAcrobotObsSize;
  static constexpr int kActions = 3;
  static constexpr int kActionDim = 0;  // discrete
  static constexpr double kActionLow = 0.0, kActionHigh = 0.0;
  static constexpr bool kWins = true;
  static AcrobotStep step(const Model& m, const State& s, int a) { return acrobot_step(m, s, a); }
  static AcrobotObs observe(const State& s) { return acrobot_observe(s); }
  static State start(Rng& rng) { return acrobot_start(rng); }
  static bool terminated(const AcrobotStep& r) { return r.terminated; }
};
using Acrobot = ControlEnv<AcrobotDynamics>;

}  // namespace fedrl
