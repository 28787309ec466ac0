// CartPole-v1 (SPEC section 12): a port of Gymnasium's classic_control/cartpole.py (CartPoleEnv,
// default reward) that reproduces its float64 trajectories bit for bit. A pole hinged on a cart
// that moves on a frictionless track; two actions push the cart left or right with a fixed force.
// Units: metres, seconds, radians, kilograms, newtons; theta = 0 is upright, positive leaning
// towards +x (pushing the cart towards +x tilts the pole towards -theta).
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
// finite and in the stated range; there the dynamics are well defined (the denominator of the
// pole's acceleration, length * (4/3 - masspole cos^2 / total_mass), is at least length / 3).
struct CartPoleConfig {
  double gravity = 9.8;     // m/s^2, >= 0
  double masscart = 1.0;    // kg, > 0
  double masspole = 0.1;    // kg, > 0
  double length = 0.5;      // m, half the pole's length (its centre of mass), > 0
  double force_mag = 10.0;  // N, >= 0: action 1 pushes with +force_mag, action 0 with -force_mag
  int max_episode_steps = 500;  // the time limit (CartPole-v1's TimeLimit), >= 1

  // Fixed, as in Gymnasium: the explicit Euler step, and the bounds whose crossing ends the
  // episode (12 degrees, in Gymnasium's expression; the cart at 2.4 m from the centre).
  static constexpr double kTau = 0.02;                                        // s
  static constexpr double kThetaThreshold = 12 * 2 * std::numbers::pi / 360;  // rad
  static constexpr double kXThreshold = 2.4;                                  // m
};

// A config's constants in the form the step uses them. total_mass and polemass_length are
// computed once, as Gymnasium computes them once in __init__. A config out of its documented
// ranges fails an internal check (the scenario layer validates user values first).
struct CartPoleModel {
  explicit CartPoleModel(const CartPoleConfig& c = {});
  CartPoleConfig config;
  double total_mass;       // masspole + masscart, kg
  double polemass_length;  // masspole * length, kg m
};

// Gymnasium's self.state, in its order.
struct CartPoleState {
  double x = 0.0;          // cart position, m
  double x_dot = 0.0;      // cart velocity, m/s
  double theta = 0.0;      // pole angle from upright, rad
  double theta_dot = 0.0;  // pole angular velocity, rad/s
};

constexpr int kCartPoleObsSize = 4;
using CartPoleObs = std::array<float, kCartPoleObsSize>;

struct CartPoleStep {
  CartPoleState state;  // after the step
  CartPoleObs obs;      // the float32 rounding of state
  double reward;        // 1.0 on every step, the terminating one included
  bool terminated;      // cartpole_terminated(state)
};

// One step of Gymnasium's dynamics from s with action 0 or 1 (checked). Pure.
CartPoleStep cartpole_step(const CartPoleModel& model, const CartPoleState& s, int action);
// |x| > 2.4 or |theta| > 12 degrees (strictly).
bool cartpole_terminated(const CartPoleState& s);
// The observation of s: each component rounded to float32.
CartPoleObs cartpole_observe(const CartPoleState& s);
// Gymnasium's start distribution: x, x_dot, theta, theta_dot, in that order, each uniform in
// [-0.05, 0.05), float64 (not rounded).
CartPoleState cartpole_start(Rng& rng);

// The Environment: observation {x, x_dot, theta, theta_dot} as float32 features; truncated when
// the step count reaches max_episode_steps (also when that step terminates, as Gymnasium's
// TimeLimit does); win is always false. Objective::kOpposite pays -1.0 per step. Stepping after
// done, or before the first reset or set_state, fails an internal check.
struct CartPoleDynamics {
  using Config = CartPoleConfig;
  using Model = CartPoleModel;
  using State = CartPoleState;
  static constexpr const char* kName = "cartpole";
  static constexpr int kObsSize = kCartPoleObsSize;
  static constexpr int kActions = 2;
  static constexpr int kActionDim = 0;  // discrete
  static constexpr double kActionLow = 0.0, kActionHigh = 0.0;
  static constexpr bool kWins = false;
  static CartPoleStep step(const Model& m, const State& s, int a) { return cartpole_step(m, s, a); }
  static CartPoleObs observe(const State& s) { return cartpole_observe(s); }
  static State start(Rng& rng) { return cartpole_start(rng); }
  static bool terminated(const CartPoleStep& r) { return r.terminated; }
};
using CartPole = ControlEnv<CartPoleDynamics>;

}  // namespace fedrl
