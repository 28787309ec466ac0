// MountainCar-v0: Gymnasium's MountainCarEnv.step in its operation order (the two velocity
// increments summed before they are added; np.clip as min(max(x, lo), hi)), so that with IEEE
// double arithmetic and the C library's cos the states are Gymnasium's bits.
#include "envs/classic_control/mountain_car.hpp"

#include <algorithm>
#include <cmath>

#include "engine/check.hpp"
#include "engine/rng.hpp"

namespace fedrl {

MountainCarModel::MountainCarModel(const MountainCarConfig& c) : config(c) {
  FEDRL_CHECK(std::isfinite(c.force) && c.force >= 0.0);
  FEDRL_CHECK(std::isfinite(c.gravity) && c.gravity >= 0.0);
  FEDRL_CHECK_GE(c.max_episode_steps, 1);
  for (int a = 0; a < 3; ++a) throttle[a] = (a - 1) * c.force;
  neg_gravity = -c.gravity;
}

bool mountain_car_terminated(const MountainCarState& s) {
  return s.position >= MountainCarConfig::kGoalPosition &&
         s.velocity >= MountainCarConfig::kGoalVelocity;
}

MountainCarObs mountain_car_observe(const MountainCarState& s) {
  return {static_cast<float>(s.position), static_cast<float>(s.velocity)};
}

MountainCarStep mountain_car_step(const MountainCarModel& m, const MountainCarState& s,
                                  int action) {
  FEDRL_CHECK(action >= 0 && action <= 2);
  using C = MountainCarConfig;
  double velocity = s.velocity + (m.throttle[action] + std::cos(3 * s.position) * m.neg_gravity);
  velocity = std::min(std::max(velocity, -C::kMaxSpeed), C::kMaxSpeed);
  double position = s.position + velocity;
  position = std::min(std::max(position, C::kMinPosition), C::kMaxPosition);
  if (position == C::kMinPosition && velocity < 0) velocity = 0.0;

  MountainCarStep r;
  r.state = {position, velocity};
  r.obs = mountain_car_observe(r.state);
  r.terminated = mountain_car_terminated(r.state);
  r.reward = -1.0;
  return r;
}

MountainCarState mountain_car_start(Rng& rng) { return {rng.uniform(-0.6, -0.4), 0.0}; }
}  // namespace fedrl
