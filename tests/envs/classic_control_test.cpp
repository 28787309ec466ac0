// The classic-control tasks (SPEC section 12) beyond the reference files: start distributions,
// random-policy statistics (classic_control_steps_test.cpp: hand-worked steps, truncation,
// objectives, clones and changed constants).
#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "engine/rng.hpp"
#include "envs/classic_control/acrobot.hpp"
#include "envs/classic_control/cartpole.hpp"
#include "envs/classic_control/mountain_car.hpp"
#include "envs/classic_control/pendulum.hpp"

using namespace fedrl;

namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

// ---------------------------------------------------------------------------------------------
// Start distributions.

namespace {
// The smallest and largest of many draws, and their mean.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  double sum = 0.0;
  int n = 0;
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    sum += v;
    ++n;
  }
  double mean() const { return sum / n; }
};

// Draws within [a, b) (or [a, b] if closed) that reach within 1e-3 of the width from both ends,
// with the mean within 5 standard errors of the middle.
void check_covers(const Range& r, double a, double b, bool closed = false) {
  const double width = b - a;
  CHECK(r.lo >= a);
  if (closed) {
    CHECK(r.hi <= b);
  } else {
    CHECK(r.hi < b);
  }
  CHECK(r.lo < a + 1e-3 * width);
  CHECK(r.hi > b - 1e-3 * width);
  const double se = width / std::sqrt(12.0 * r.n);
  CHECK(std::fabs(r.mean() - (a + b) / 2) < 5 * se);
}

constexpr int kDraws = 100000;
}  // namespace

TEST_CASE("CartPole starts uniform in [-0.05, 0.05)^4, float64") {
  Rng rng(11);
  Range r[4];
  bool any_not_float = false;
  for (int i = 0; i < kDraws; ++i) {
    const CartPoleState s = cartpole_start(rng);
    const double v[4] = {s.x, s.x_dot, s.theta, s.theta_dot};
    for (int k = 0; k < 4; ++k) {
      r[k].add(v[k]);
      any_not_float = any_not_float || static_cast<float>(v[k]) != v[k];
    }
  }
  for (const Range& k : r) check_covers(k, -0.05, 0.05);
  CHECK(any_not_float);  // not rounded to float32
  // reset() draws the same values, and observes them.
  Rng a(5), b(5);
  CartPole env;
  env.reset(a);
  const CartPoleState s = cartpole_start(b);
  CHECK(env.state().x == s.x);
  CHECK(env.state().theta_dot == s.theta_dot);
  CHECK(env.steps() == 0);
  const CartPoleObs o = cartpole_observe(s);
  CHECK(env.observation().features == std::vector<float>(o.begin(), o.end()));
  CHECK(env.observation().index == -1);
}

TEST_CASE("Acrobot starts uniform in [-0.1, 0.1]^4, rounded to float32") {
  Rng rng(12);
  Range r[4];
  int not_float = 0;
  for (int i = 0; i < kDraws; ++i) {
    const AcrobotState s = acrobot_start(rng);
    const double v[4] = {s.theta1, s.theta2, s.dtheta1, s.dtheta2};
    for (int k = 0; k < 4; ++k) {
      r[k].add(v[k]);
      not_float += static_cast<double>(static_cast<float>(v[k])) != v[k];
    }
  }
  CHECK(not_float == 0);
  // Rounding to float32 can reach 0.1f = 0.10000000149..., just above 0.1.
  for (const Range& k : r) check_covers(k, -0.1f, 0.1f, true);
  Rng a(5), b(5);
  Acrobot env;
  env.reset(a);
  CHECK(env.state().theta1 == acrobot_start(b).theta1);
  CHECK(env.observation().features.size() == 6);
}

TEST_CASE("MountainCar starts at rest, position uniform in [-0.6, -0.4)") {
  Rng rng(13);
  Range pos;
  int moving = 0;
  for (int i = 0; i < kDraws; ++i) {
    const MountainCarState s = mountain_car_start(rng);
    pos.add(s.position);
    moving += s.velocity != 0.0;
  }
  CHECK(moving == 0);
  check_covers(pos, -0.6, -0.4);
}

TEST_CASE("Pendulum starts uniform in [-pi, pi) x [-1, 1)") {
  Rng rng(14);
  Range th, thdot;
  for (int i = 0; i < kDraws; ++i) {
    const PendulumState s = pendulum_start(rng);
    th.add(s.theta);
    thdot.add(s.theta_dot);
  }
  check_covers(th, -kPi, kPi);
  check_covers(thdot, -1.0, 1.0);
}

// ---------------------------------------------------------------------------------------------
// Random policies.

TEST_CASE("CartPole under a uniform random policy lasts about 22 steps") {
  // A long run of this port (10^7 episodes, Rng(1)) gives a mean of 22.253 steps (standard
  // error 0.004) and a standard deviation of 11.86 (CartPole-v1's known value is about 22.3), so
  // the mean of 20000 episodes has a standard error of 0.084: [21.8, 22.7] is 5 of them on each
  // side of 22.25.
  CartPole env;
  Rng rng(2024);
  constexpr int kEpisodes = 20000;
  long total = 0;
  int truncated = 0, wins = 0, miscounted = 0;
  for (int e = 0; e < kEpisodes; ++e) {
    env.reset(rng);
    StepResult r;
    int n = 0;
    do {
      r = env.step(static_cast<int>(rng.uniform_int(2)), rng);
      ++n;
      wins += r.win;
    } while (!r.done);
    miscounted += n != env.steps();
    truncated += r.truncated;
    total += n;
  }
  CHECK(wins == 0);
  CHECK(miscounted == 0);
  const double mean = static_cast<double>(total) / kEpisodes;
  MESSAGE("random CartPole: mean episode length " << mean << " over " << kEpisodes << " episodes");
  CHECK(mean > 21.8);
  CHECK(mean < 22.7);
  CHECK(truncated == 0);
}

TEST_CASE("MountainCar under a uniform random policy never reaches the goal") {
  MountainCar env;
  Rng rng(7);
  int wrong_reward = 0, short_episodes = 0, not_truncated = 0, wins = 0;
  for (int e = 0; e < 1000; ++e) {
    env.reset(rng);
    StepResult r;
    int n = 0;
    do {
      r = env.step(static_cast<int>(rng.uniform_int(3)), rng);
      ++n;
      wrong_reward += r.reward != -1.0;
    } while (!r.done);
    short_episodes += n != 200;
    not_truncated += !r.truncated;
    wins += r.win;
  }
  CHECK(wrong_reward == 0);
  CHECK(short_episodes == 0);
  CHECK(not_truncated == 0);
  CHECK(wins == 0);
}

TEST_CASE("Pendulum under uniform torques never terminates and is truncated at 200") {
  Pendulum env;
  Rng rng(8);
  double lo = 0.0, hi = -100.0;
  int wrong_flags = 0, too_fast = 0;
  for (int e = 0; e < 1000; ++e) {
    env.reset(rng);
    for (int t = 1; t <= 200; ++t) {
      const double u = rng.uniform(-2.0, 2.0);
      const StepResult r = env.step_continuous(&u, rng);
      wrong_flags += r.done != (t == 200) || r.truncated != (t == 200) || r.win;
      lo = std::min(lo, r.reward);
      hi = std::max(hi, r.reward);
      too_fast += std::fabs(env.state().theta_dot) > 8.0;
    }
  }
  CHECK(wrong_flags == 0);
  CHECK(too_fast == 0);
  CHECK(hi <= 0.0);
  CHECK(lo >= -16.2736044);
  MESSAGE("random Pendulum: rewards in [" << lo << ", " << hi << "]");
}

TEST_CASE("Acrobot under a uniform random policy: how often it terminates") {
  // A long run of this port (10^5 episodes, after the CartPole run above on the same Rng(1))
  // terminates before the time limit in 1.47% of episodes (standard error 0.04%); over 10000
  // episodes the standard error of the fraction is 0.12%, so [0.85%, 2.1%] is 5 of them on
  // each side.
  Acrobot env;
  Rng rng(9);
  constexpr int kEpisodes = 10000;
  int terminated = 0, wrong_reward = 0, early_end = 0;
  for (int e = 0; e < kEpisodes; ++e) {
    env.reset(rng);
    StepResult r;
    do {
      r = env.step(static_cast<int>(rng.uniform_int(3)), rng);
      wrong_reward += r.reward != (r.win ? 0.0 : -1.0);
    } while (!r.done);
    early_end += !r.win && env.steps() != 500;
    terminated += r.win;
  }
  CHECK(wrong_reward == 0);
  CHECK(early_end == 0);
  const double fraction = static_cast<double>(terminated) / kEpisodes;
  MESSAGE("random Acrobot: " << terminated << " of " << kEpisodes
                             << " episodes terminate before 500 steps (" << fraction << ")");
  CHECK(fraction > 0.0085);
  CHECK(fraction < 0.021);
}
