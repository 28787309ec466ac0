// CartPole-v1: Gymnasium's CartPoleEnv.step in its operation order (every square written x * x,
// products and quotients left to right as Python evaluates them), so that with IEEE double
// arithmetic, the C library's sin and cos and no FMA contraction the states are Gymnasium's bits.
#include "envs/classic_control/cartpole.hpp"

#include <algorithm>
#include <cmath>

#include "engine/check.hpp"
#include "engine/rng.hpp"

namespace fedrl {

CartPoleModel::CartPoleModel(const CartPoleConfig& c)
    : config(c), total_mass(c.masspole + c.masscart), polemass_length(c.masspole * c.length) {
  FEDRL_CHECK(std::isfinite(c.gravity) && c.gravity >= 0.0);
  FEDRL_CHECK(std::isfinite(c.masscart) && c.masscart > 0.0);
  FEDRL_CHECK(std::isfinite(c.masspole) && c.masspole > 0.0);
  FEDRL_CHECK(std::isfinite(c.length) && c.length > 0.0);
  FEDRL_CHECK(std::isfinite(c.force_mag) && c.force_mag >= 0.0);
  FEDRL_CHECK_GE(c.max_episode_steps, 1);
}

bool cartpole_terminated(const CartPoleState& s) {
  return s.x < -CartPoleConfig::kXThreshold || s.x > CartPoleConfig::kXThreshold ||
         s.theta < -CartPoleConfig::kThetaThreshold || s.theta > CartPoleConfig::kThetaThreshold;
}

CartPoleObs cartpole_observe(const CartPoleState& s) {
  return {static_cast<float>(s.x), static_cast<float>(s.x_dot), static_cast<float>(s.theta),
          static_cast<float>(s.theta_dot)};
}

CartPoleStep cartpole_step(const CartPoleModel& m, const CartPoleState& s, int action) {
  FEDRL_CHECK(action == 0 || action == 1);
  const CartPoleConfig& c = m.config;
  const double force = action == 1 ? c.force_mag : -c.force_mag;
  const double costheta = std::cos(s.theta);
  const double sintheta = std::sin(s.theta);
  const double temp =
      (force + m.polemass_length * (s.theta_dot * s.theta_dot) * sintheta) / m.total_mass;
  const double thetaacc =
      (c.gravity * sintheta - costheta * temp) /
      (c.length * (4.0 / 3.0 - c.masspole * (costheta * costheta) / m.total_mass));
  const double xacc = temp - m.polemass_length * thetaacc * costheta / m.total_mass;

  CartPoleStep r;
  // Explicit Euler: the positions advance with the old velocities.
  r.state.x = s.x + CartPoleConfig::kTau * s.x_dot;
  r.state.x_dot = s.x_dot + CartPoleConfig::kTau * xacc;
  r.state.theta = s.theta + CartPoleConfig::kTau * s.theta_dot;
  r.state.theta_dot = s.theta_dot + CartPoleConfig::kTau * thetaacc;
  r.obs = cartpole_observe(r.state);
  r.terminated = cartpole_terminated(r.state);
  r.reward = 1.0;
  return r;
}

CartPoleState cartpole_start(Rng& rng) {
  CartPoleState s;
  s.x = rng.uniform(-0.05, 0.05);
  s.x_dot = rng.uniform(-0.05, 0.05);
  s.theta = rng.uniform(-0.05, 0.05);
  s.theta_dot = rng.uniform(-0.05, 0.05);
  return s;
}
}  // namespace fedrl
