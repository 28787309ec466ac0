// Pendulum-v1: Gymnasium's PendulumEnv.step in its operation order (every square written x * x;
// the velocity clipped before it advances the angle; np.clip as min(max(x, lo), hi)), in float64
// throughout, so that with IEEE double arithmetic, the C library's sin and cos and no FMA
// contraction the states and rewards are Gymnasium's bits.
#include "envs/classic_control/pendulum.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/check.hpp"
#include "engine/fmath.hpp"
#include "engine/rng.hpp"

namespace fedrl {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

PendulumModel::PendulumModel(const PendulumConfig& c)
    : config(c), gravity_coeff(3 * c.g / (2 * c.l)), torque_coeff(3.0 / (c.m * (c.l * c.l))) {
  FEDRL_CHECK(std::isfinite(c.g) && c.g >= 0.0);
  FEDRL_CHECK(std::isfinite(c.m) && c.m > 0.0);
  FEDRL_CHECK(std::isfinite(c.l) && c.l > 0.0);
  FEDRL_CHECK_GE(c.max_episode_steps, 1);
}

double pendulum_angle_normalize(double x) {
  // NumPy's float remainder: fmod, moved into [0, 2 pi) when it is negative.
  constexpr double kTwoPi = 2 * kPi;
  double r = fm::fmod(x + kPi, kTwoPi);
  if (r < 0) r += kTwoPi;
  return r - kPi;
}

PendulumObs pendulum_observe(const PendulumState& s) {
  return {static_cast<float>(std::cos(s.theta)), static_cast<float>(std::sin(s.theta)),
          static_cast<float>(s.theta_dot)};
}

PendulumStep pendulum_step(const PendulumModel& m, const PendulumState& s, double u) {
  using C = PendulumConfig;
  u = std::min(std::max(u, -C::kMaxTorque), C::kMaxTorque);
  const double th = pendulum_angle_normalize(s.theta);
  const double costs = th * th + 0.1 * (s.theta_dot * s.theta_dot) + 0.001 * (u * u);
  double newthdot =
      s.theta_dot + (m.gravity_coeff * std::sin(s.theta) + m.torque_coeff * u) * C::kDt;
  newthdot = std::min(std::max(newthdot, -C::kMaxSpeed), C::kMaxSpeed);
  const double newth = s.theta + newthdot * C::kDt;

  PendulumStep r;
  r.state = {newth, newthdot};
  r.obs = pendulum_observe(r.state);
  r.reward = -costs;
  return r;
}

PendulumState pendulum_start(Rng& rng) {
  PendulumState s;
  s.theta = rng.uniform(-kPi, kPi);
  s.theta_dot = rng.uniform(-1.0, 1.0);
  return s;
}
}  // namespace fedrl
