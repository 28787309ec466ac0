// Acrobot-v1: Gymnasium's AcrobotEnv._dsdt ("book") and rk4 in their operation order (every
// square written x * x, products left to right as Python evaluates them, the gravity terms as
// cos(angle - pi/2), as written), so that with IEEE double arithmetic, the C library's sin and
// cos and no FMA contraction the states are Gymnasium's bits.
#include "envs/classic_control/acrobot.hpp"

#include <algorithm>
#include <cmath>

#include "engine/check.hpp"
#include "engine/rng.hpp"

namespace fedrl {
namespace {
constexpr double kPi = std::numbers::pi;

// d/dt of (theta1, theta2, dtheta1, dtheta2) under torque a; the torque's own derivative
// (Gymnasium's fifth component) is 0, so it stays a through the RK4 stages.
struct Derivative {
  double dtheta1, dtheta2, ddtheta1, ddtheta2;
};

inline Derivative dsdt(const AcrobotModel& m, double theta1, double theta2, double dtheta1,
                       double dtheta2, double a) {
  constexpr double kI1 = AcrobotConfig::kMoi;
  constexpr double kI2 = AcrobotConfig::kMoi;
  const double cos2 = std::cos(theta2);
  const double sin2 = std::sin(theta2);
  const double d1 = m.m1_lc1_sq + m.m2 * (m.l1_sq_lc2_sq + m.two_l1_lc2 * cos2) + kI1 + kI2;
  const double d2 = m.m2 * (m.lc2_sq + m.l1_lc2 * cos2) + kI2;
  const double phi2 = m.m2_lc2_g * std::cos(theta1 + theta2 - kPi / 2.0);
  const double phi1 = m.neg_m2_l1_lc2 * (dtheta2 * dtheta2) * sin2 -
                      m.two_m2_l1_lc2 * dtheta2 * dtheta1 * sin2 +
                      m.m1_lc1_m2_l1_g * std::cos(theta1 - kPi / 2) + phi2;
  const double ddtheta2 = (a + d2 / d1 * phi1 - m.m2_l1_lc2 * (dtheta1 * dtheta1) * sin2 - phi2) /
                          (m.m2_lc2_sq_i2 - (d2 * d2) / d1);
  const double ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
  return {dtheta1, dtheta2, ddtheta1, ddtheta2};
}

}  // namespace

AcrobotModel::AcrobotModel(const AcrobotConfig& c) : config(c) {
  FEDRL_CHECK(std::isfinite(c.link_length_1) && c.link_length_1 > 0.0);
  FEDRL_CHECK(std::isfinite(c.link_length_2) && c.link_length_2 > 0.0);
  FEDRL_CHECK(std::isfinite(c.link_mass_1) && c.link_mass_1 > 0.0);
  FEDRL_CHECK(std::isfinite(c.link_mass_2) && c.link_mass_2 > 0.0);
  FEDRL_CHECK_GE(c.max_episode_steps, 1);
  const double m1 = c.link_mass_1, l1 = c.link_length_1;
  const double lc1 = AcrobotConfig::kComPos, lc2 = AcrobotConfig::kComPos;
  const double g = AcrobotConfig::kGravity, i2 = AcrobotConfig::kMoi;
  m2 = c.link_mass_2;
  m1_lc1_sq = m1 * (lc1 * lc1);
  l1_sq_lc2_sq = l1 * l1 + lc2 * lc2;
  two_l1_lc2 = 2 * l1 * lc2;
  lc2_sq = lc2 * lc2;
  l1_lc2 = l1 * lc2;
  m2_lc2_g = m2 * lc2 * g;
  neg_m2_l1_lc2 = -m2 * l1 * lc2;
  two_m2_l1_lc2 = 2 * m2 * l1 * lc2;
  m1_lc1_m2_l1_g = (m1 * lc1 + m2 * l1) * g;
  m2_l1_lc2 = m2 * l1 * lc2;
  m2_lc2_sq_i2 = m2 * (lc2 * lc2) + i2;
}

double acrobot_wrap(double x) {
  constexpr double kDiff = kPi - -kPi;
  while (x > kPi) x = x - kDiff;
  while (x < -kPi) x = x + kDiff;
  return x;
}

bool acrobot_terminated(const AcrobotState& s) {
  return -std::cos(s.theta1) - std::cos(s.theta2 + s.theta1) > 1.0;
}

AcrobotObs acrobot_observe(const AcrobotState& s) {
  return {static_cast<float>(std::cos(s.theta1)), static_cast<float>(std::sin(s.theta1)),
          static_cast<float>(std::cos(s.theta2)), static_cast<float>(std::sin(s.theta2)),
          static_cast<float>(s.dtheta1),          static_cast<float>(s.dtheta2)};
}

AcrobotStep acrobot_step(const AcrobotModel& m, const AcrobotState& s, int action) {
  FEDRL_CHECK(action >= 0 && action <= 2);
  const double a = AcrobotConfig::kTorques[action];
  // Gymnasium's rk4 over t = [0, dt]: dt2 = dt / 2.0, the stages y0 + dt2 k1, y0 + dt2 k2,
  // y0 + dt k3, and y0 + dt / 6.0 * (k1 + 2 k2 + 2 k3 + k4), component by component.
  constexpr double kH = AcrobotConfig::kDt;
  constexpr double kH2 = kH / 2.0;
  constexpr double kH6 = kH / 6.0;
  const Derivative k1 = dsdt(m, s.theta1, s.theta2, s.dtheta1, s.dtheta2, a);
  const Derivative k2 = dsdt(m, s.theta1 + kH2 * k1.dtheta1, s.theta2 + kH2 * k1.dtheta2,
                             s.dtheta1 + kH2 * k1.ddtheta1, s.dtheta2 + kH2 * k1.ddtheta2, a);
  const Derivative k3 = dsdt(m, s.theta1 + kH2 * k2.dtheta1, s.theta2 + kH2 * k2.dtheta2,
                             s.dtheta1 + kH2 * k2.ddtheta1, s.dtheta2 + kH2 * k2.ddtheta2, a);
  const Derivative k4 = dsdt(m, s.theta1 + kH * k3.dtheta1, s.theta2 + kH * k3.dtheta2,
                             s.dtheta1 + kH * k3.ddtheta1, s.dtheta2 + kH * k3.ddtheta2, a);
  const double theta1 =
      s.theta1 + kH6 * (k1.dtheta1 + 2 * k2.dtheta1 + 2 * k3.dtheta1 + k4.dtheta1);
  const double theta2 =
      s.theta2 + kH6 * (k1.dtheta2 + 2 * k2.dtheta2 + 2 * k3.dtheta2 + k4.dtheta2);
  const double dtheta1 =
      s.dtheta1 + kH6 * (k1.ddtheta1 + 2 * k2.ddtheta1 + 2 * k3.ddtheta1 + k4.ddtheta1);
  const double dtheta2 =
      s.dtheta2 + kH6 * (k1.ddtheta2 + 2 * k2.ddtheta2 + 2 * k3.ddtheta2 + k4.ddtheta2);

  AcrobotStep r;
  r.state.theta1 = acrobot_wrap(theta1);
  r.state.theta2 = acrobot_wrap(theta2);
  // Gymnasium's bound(): min(max(x, lo), hi).
  r.state.dtheta1 = std::min(std::max(dtheta1, -AcrobotConfig::kMaxVel1), AcrobotConfig::kMaxVel1);
  r.state.dtheta2 = std::min(std::max(dtheta2, -AcrobotConfig::kMaxVel2), AcrobotConfig::kMaxVel2);
  // The observation's cos theta1 serves the termination test too.
  const double cos1 = std::cos(r.state.theta1);
  r.obs = {static_cast<float>(cos1),
           static_cast<float>(std::sin(r.state.theta1)),
           static_cast<float>(std::cos(r.state.theta2)),
           static_cast<float>(std::sin(r.state.theta2)),
           static_cast<float>(r.state.dtheta1),
           static_cast<float>(r.state.dtheta2)};
  r.terminated = -cos1 - std::cos(r.state.theta2 + r.state.theta1) > 1.0;
  r.reward = r.terminated ? 0.0 : -1.0;
  return r;
}

AcrobotState acrobot_start(Rng& rng) {
  AcrobotState s;
  s.theta1 = static_cast<float>(rng.uniform(-0.1, 0.1));
  s.theta2 = static_cast<float>(rng.uniform(-0.1, 0.1));
  s.dtheta1 = static_cast<float>(rng.uniform(-0.1, 0.1));
  s.dtheta2 = static_cast<float>(rng.uniform(-0.1, 0.1));
  return s;
}
}  // namespace fedrl
