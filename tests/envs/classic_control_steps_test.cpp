// The classic-control tasks (SPEC section 12): hand-worked steps, truncation, objectives, clones
// and changed constants.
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
// Hand-worked values.

TEST_CASE("CartPole: one step from rest with action 1, by hand") {
  // force = +10, sin 0 = 0, cos 0 = 1, total_mass = 1.1, polemass_length = 0.05:
  //   temp     = (10 + 0.05 * 0^2 * 0) / 1.1                  = 100/11
  //   thetaacc = (9.8 * 0 - 1 * 100/11) / (0.5 * (4/3 - 0.1 * 1 / 1.1))
  //            = -(100/11) / (0.5 * 41/33) = -(100/11) / (41/66) = -600/41
  //   xacc     = 100/11 - 0.05 * (-600/41) * 1 / 1.1 = 100/11 + 300/451 = 4400/451 = 400/41
  // Euler with tau = 0.02: x = 0, x_dot = 0.02 * 400/41 = 8/41, theta = 0,
  // theta_dot = 0.02 * (-600/41) = -12/41.
  const CartPoleModel model;
  const CartPoleStep r = cartpole_step(model, {0.0, 0.0, 0.0, 0.0}, 1);
  CHECK(r.state.x == 0.0);
  CHECK(std::fabs(r.state.x_dot - 8.0 / 41.0) <= 1e-15);
  CHECK(r.state.theta == 0.0);
  CHECK(std::fabs(r.state.theta_dot - -12.0 / 41.0) <= 1e-15);
  CHECK(r.reward == 1.0);
  CHECK_FALSE(r.terminated);
  // Action 0 mirrors it.
  const CartPoleStep l = cartpole_step(model, {0.0, 0.0, 0.0, 0.0}, 0);
  CHECK(l.state.x_dot == -r.state.x_dot);
  CHECK(l.state.theta_dot == -r.state.theta_dot);
  CHECK(CartPoleConfig::kThetaThreshold == 0.20943951023931953);
}

TEST_CASE("CartPole terminates past 12 degrees or 2.4 m, and pays 1 on that step") {
  const CartPoleModel model;
  // theta_dot carries theta past the threshold in one step: 0.2 + 0.02 * 1 = 0.22 > 0.2094.
  const CartPoleStep r = cartpole_step(model, {0.0, 0.0, 0.2, 1.0}, 1);
  CHECK(r.terminated);
  CHECK(r.reward == 1.0);
  CHECK(cartpole_terminated({2.41, 0.0, 0.0, 0.0}));
  CHECK(cartpole_terminated({-2.41, 0.0, 0.0, 0.0}));
  CHECK_FALSE(cartpole_terminated({2.4, 0.0, CartPoleConfig::kThetaThreshold, 0.0}));
  CHECK(cartpole_terminated({0.0, 0.0, -0.21, 0.0}));
}

TEST_CASE("Pendulum: one step's reward, by hand") {
  const PendulumModel model;
  // theta = 1, theta_dot = 2, u = 3 clipped to 2: cost = 1^2 + 0.1 * 2^2 + 0.001 * 2^2
  // = 1 + 0.4 + 0.004 = 1.404.
  const PendulumStep r = pendulum_step(model, {1.0, 2.0}, 3.0);
  CHECK(std::fabs(r.reward - -1.404) <= 1e-15);
  // theta_dot' = 2 + (15 sin 1 + 3 * 2) * 0.05, then theta' = 1 + theta_dot' * 0.05.
  const double thdot = 2.0 + (15.0 * std::sin(1.0) + 6.0) * 0.05;
  CHECK(r.state.theta_dot == thdot);
  CHECK(r.state.theta == 1.0 + thdot * 0.05);
  // theta = 7 normalises to 7 - 2 pi = 0.71681469282041...; theta = -7 to -(7 - 2 pi); the
  // cost of 7 with theta_dot = 0 and u = -0.5: 0.71681469282041^2 + 0.001 * 0.25 = 0.51406...
  CHECK(std::fabs(pendulum_angle_normalize(7.0) - (7.0 - 2 * kPi)) <= 1e-15);
  CHECK(std::fabs(pendulum_angle_normalize(-7.0) - (2 * kPi - 7.0)) <= 1e-15);
  CHECK(pendulum_angle_normalize(kPi) == -kPi);  // [-pi, pi)
  const double a = 7.0 - 2 * kPi;
  CHECK(std::fabs(pendulum_step(model, {7.0, 0.0}, -0.5).reward - -(a * a + 0.00025)) <= 1e-15);
  // The lowest reward: at theta = pi, |theta_dot| = 8, |u| = 2: -(pi^2 + 6.4 + 0.004).
  const double worst = pendulum_step(model, {kPi, 8.0}, 2.0).reward;
  CHECK(std::fabs(worst - -16.2736044) < 1e-7);
}

TEST_CASE("Pendulum clips the velocity to 8 before it advances the angle (v1)") {
  const PendulumModel model;
  // theta_dot = 7.9, theta = pi/2, u = 2: 7.9 + (15 + 6) * 0.05 = 8.95, clipped to 8.
  const PendulumStep r = pendulum_step(model, {kPi / 2, 7.9}, 2.0);
  CHECK(r.state.theta_dot == 8.0);
  CHECK(r.state.theta == kPi / 2 + 8.0 * 0.05);
  // The torque is clipped to [-2, 2]: 5 and 2 give the same step.
  const PendulumStep a = pendulum_step(model, {0.3, 0.1}, 5.0);
  const PendulumStep b = pendulum_step(model, {0.3, 0.1}, 2.0);
  CHECK(a.state.theta_dot == b.state.theta_dot);
  CHECK(a.reward == b.reward);
}

TEST_CASE("MountainCar: the left wall stops the car") {
  const MountainCarModel model;
  // position -1.19, velocity -0.02, push left: velocity -0.02 + (-0.001 - 0.0025 cos(-3.57))
  // = -0.0197..., position -1.2097... is clipped to -1.2, and the leftward velocity zeroed.
  const MountainCarStep r = mountain_car_step(model, {-1.19, -0.02}, 0);
  CHECK(r.state.position == -1.2);
  CHECK(r.state.velocity == 0.0);
  CHECK_FALSE(std::signbit(r.state.velocity));
  CHECK(r.reward == -1.0);
  CHECK_FALSE(r.terminated);
  // At the wall with a rightward velocity, the velocity stays.
  const MountainCarStep s = mountain_car_step(model, {-1.2, 0.0}, 2);
  CHECK(s.state.velocity > 0.0);
  CHECK(s.state.position == -1.2 + s.state.velocity);
  // The speed limit: -0.069 + (-0.001 - 0.0025 cos 0) = -0.0725 is clipped to -0.07.
  const MountainCarStep v = mountain_car_step(model, {0.0, -0.069}, 0);
  CHECK(v.state.velocity == -0.07);
  CHECK(v.state.position == -0.07);
  // The goal: position >= 0.5 with velocity >= 0.
  CHECK(mountain_car_step(model, {0.49, 0.02}, 2).terminated);
  CHECK(mountain_car_terminated({0.5, 0.0}));
  CHECK_FALSE(mountain_car_terminated({0.55, -0.001}));
}

TEST_CASE("Acrobot wraps an angle above pi") {
  const AcrobotModel model;
  // theta1 = 3.1 moving at 2 rad/s passes pi within the step and comes back near -pi: the same
  // motion as from theta1 = 3.1 - 2 pi, up to rounding.
  const AcrobotStep r = acrobot_step(model, {3.1, 0.0, 2.0, 0.0}, 1);
  const AcrobotStep shifted = acrobot_step(model, {3.1 - 2 * kPi, 0.0, 2.0, 0.0}, 1);
  CHECK(r.state.theta1 >= -kPi);
  CHECK(r.state.theta1 < -kPi + 1.0);
  CHECK(std::fabs(r.state.theta1 - shifted.state.theta1) <= 1e-12);
  CHECK(std::fabs(r.state.dtheta1 - shifted.state.dtheta1) <= 1e-12);
  // wrap() subtracts (or adds) 2 pi as often as needed.
  CHECK(acrobot_wrap(kPi) == kPi);
  CHECK(acrobot_wrap(-kPi) == -kPi);
  CHECK(acrobot_wrap(kPi + 0.5) == (kPi + 0.5) - 2 * kPi);
  CHECK(std::fabs(acrobot_wrap(0.5 + 6 * kPi) - 0.5) <= 1e-14);
  CHECK(std::fabs(acrobot_wrap(0.5 - 6 * kPi) - 0.5) <= 1e-14);
  // Velocities are clipped to 4 pi and 9 pi.
  const AcrobotStep v = acrobot_step(model, {0.0, 0.0, 20.0, -40.0}, 1);
  CHECK(v.state.dtheta1 == 4 * kPi);
  CHECK(v.state.dtheta2 == -9 * kPi);
  // Upright links are terminal, and the step that gets there pays 0.
  CHECK(acrobot_terminated({kPi, 0.0, 0.0, 0.0}));
  CHECK_FALSE(acrobot_terminated({0.0, 0.0, 0.0, 0.0}));
  const AcrobotStep up = acrobot_step(model, {kPi, 0.0, 0.0, 0.0}, 1);
  CHECK(up.terminated);
  CHECK(up.reward == 0.0);
}

// ---------------------------------------------------------------------------------------------
// The Environment contract.

TEST_CASE("Environment shapes and action spaces") {
  CartPole cp;
  Acrobot ac;
  MountainCar mc;
  Pendulum pe;
  CHECK(cp.num_actions() == 2);
  CHECK(ac.num_actions() == 3);
  CHECK(mc.num_actions() == 3);
  CHECK(pe.num_actions() == 0);
  CHECK(cp.action_dim() == 0);
  CHECK(pe.action_dim() == 1);
  CHECK(pe.action_low(0) == -2.0);
  CHECK(pe.action_high(0) == 2.0);
  CHECK(cp.feature_shape() == std::vector<int>{4});
  CHECK(ac.feature_shape() == std::vector<int>{6});
  CHECK(mc.feature_shape() == std::vector<int>{2});
  CHECK(pe.feature_shape() == std::vector<int>{3});
  for (const Environment* e : std::initializer_list<const Environment*>{&cp, &ac, &mc, &pe}) {
    CHECK(e->num_states() == 0);
    CHECK(e->observation().index == -1);
    CHECK(static_cast<int>(e->observation().features.size()) == e->feature_shape()[0]);
  }
  CHECK(cp.name() == "cartpole");
  CHECK(ac.name() == "acrobot");
  CHECK(mc.name() == "mountain_car");
  CHECK(pe.name() == "pendulum");
  CHECK(cp.config().max_episode_steps == 500);
  CHECK(ac.config().max_episode_steps == 500);
  CHECK(mc.config().max_episode_steps == 200);
  CHECK(pe.config().max_episode_steps == 200);
}

TEST_CASE("truncation at max_episode_steps is kept apart from termination") {
  // CartPole episode 22 of the reference is truncated at 500 without terminating; here a short
  // limit truncates a balanced pole, and a terminating last step sets both flags' effects.
  CartPoleConfig c;
  c.max_episode_steps = 3;
  CartPole env(c);
  Rng rng(1);
  env.set_state({0.0, 0.0, 0.0, 0.0});
  CHECK_FALSE(env.step(1, rng).done);
  CHECK_FALSE(env.step(0, rng).done);
  const StepResult r = env.step(1, rng);
  CHECK(r.done);
  CHECK(r.truncated);
  CHECK_FALSE(r.win);
  // The last allowed step also terminates: truncated (as Gymnasium's TimeLimit) and done.
  env.set_state({0.0, 0.0, 0.2, 1.0}, 2);
  const StepResult both = env.step(1, rng);
  CHECK(both.done);
  CHECK(both.truncated);
  CHECK(cartpole_terminated(env.state()));
  // Terminating before the limit: done, not truncated.
  env.set_state({0.0, 0.0, 0.2, 1.0}, 0);
  const StepResult term = env.step(1, rng);
  CHECK(term.done);
  CHECK_FALSE(term.truncated);
  // MountainCar's goal is a win.
  MountainCar mc;
  mc.set_state({0.49, 0.02});
  const StepResult goal = mc.step(2, rng);
  CHECK(goal.done);
  CHECK(goal.win);
  CHECK_FALSE(goal.truncated);
}

TEST_CASE("Objective::kOpposite negates the reward and leaves the dynamics") {
  Rng rng(3);
  {
    CartPole a, b;
    b.set_objective(Objective::kOpposite);
    a.set_state({0.01, 0.02, 0.03, 0.04});
    b.set_state({0.01, 0.02, 0.03, 0.04});
    const StepResult ra = a.step(1, rng), rb = b.step(1, rng);
    CHECK(ra.reward == 1.0);
    CHECK(rb.reward == -1.0);
    CHECK(a.state().theta == b.state().theta);
  }
  {
    Acrobot a, b;
    b.set_objective(Objective::kOpposite);
    a.set_state({0.1, 0.2, 0.3, 0.4});
    b.set_state({0.1, 0.2, 0.3, 0.4});
    CHECK(a.step(2, rng).reward == -1.0);
    CHECK(b.step(2, rng).reward == 1.0);
    CHECK(a.state().theta2 == b.state().theta2);
    Acrobot c;
    c.set_objective(Objective::kOpposite);
    c.set_state({kPi, 0.0, 0.0, 0.0});
    const StepResult up = c.step(1, rng);
    CHECK(up.reward == 0.0);
    CHECK(up.win);
  }
  {
    MountainCar a, b;
    b.set_objective(Objective::kOpposite);
    a.set_state({-0.5, 0.0});
    b.set_state({-0.5, 0.0});
    CHECK(a.step(0, rng).reward == -1.0);
    CHECK(b.step(0, rng).reward == 1.0);
    CHECK(a.state().position == b.state().position);
  }
  {
    Pendulum a, b;
    b.set_objective(Objective::kOpposite);
    a.set_state({1.0, 2.0});
    b.set_state({1.0, 2.0});
    const double u = 0.7;
    const double ra = a.step_continuous(&u, rng).reward;
    CHECK(ra < 0.0);
    CHECK(b.step_continuous(&u, rng).reward == -ra);
    CHECK(a.state().theta == b.state().theta);
    b.set_objective(Objective::kNormal);
    CHECK(b.step_continuous(&u, rng).reward < 0.0);
  }
}

TEST_CASE("clone() copies the state, the step count, the objective and the constants") {
  Rng rng(4);
  CartPoleConfig c;
  c.length = 1.0;
  c.gravity = 9.81;
  CartPole env(c);
  env.set_objective(Objective::kOpposite);
  env.reset(rng);
  env.step(1, rng);
  env.step(0, rng);
  std::unique_ptr<Environment> copy = env.clone();
  auto* cp = dynamic_cast<CartPole*>(copy.get());
  REQUIRE(cp != nullptr);
  CHECK(cp->config().length == 1.0);
  CHECK(cp->config().gravity == 9.81);
  CHECK(cp->steps() == 2);
  CHECK(cp->state().theta == env.state().theta);
  CHECK(cp->observation().features == env.observation().features);
  for (int i = 0; i < 5; ++i) {
    const int a = i % 2;
    const StepResult r1 = env.step(a, rng), r2 = copy->step(a, rng);
    CHECK(r1.reward == -1.0);
    CHECK(r2.reward == -1.0);
    CHECK(cp->state().x_dot == env.state().x_dot);
  }
  // The other tasks' clones: the same steps taken, the same constants, and the same episode
  // from there on, to the same last step.
  auto same_episode = [](Environment& a, Environment& b, auto action) {
    int steps = 0;
    for (;;) {
      const StepResult ra = action(a), rb = action(b);
      ++steps;
      CHECK(ra.reward == rb.reward);
      CHECK(a.observation().features == b.observation().features);
      CHECK(ra.done == rb.done);
      if (ra.done || rb.done) return steps;
    }
  };
  // An action that depends on the observation only, so both copies take the same ones.
  auto discrete = [&rng](int n) {
    return [&rng, n](Environment& e) {
      return e.step(static_cast<int>(std::fabs(e.observation().features[0]) * 1000) % n, rng);
    };
  };
  AcrobotConfig acc;
  acc.link_mass_2 = 1.5;
  Acrobot ac(acc);
  ac.set_state({0.1, -0.2, 0.3, -0.4}, 7);
  ac.step(2, rng);
  auto ac2 = ac.clone();
  const auto& ac2r = dynamic_cast<const Acrobot&>(*ac2);
  CHECK(ac2r.config().link_mass_2 == 1.5);
  CHECK(ac2r.steps() == 8);
  CHECK(ac2r.state().theta1 == ac.state().theta1);
  const int ac_steps = same_episode(ac, *ac2, discrete(3));
  CHECK(ac2r.steps() == 8 + ac_steps);
  MountainCarConfig mcc;
  mcc.force = 0.002;
  MountainCar mc(mcc);
  mc.set_state({-0.5, 0.01}, 3);
  auto mc2 = mc.clone();
  const auto& mc2r = dynamic_cast<const MountainCar&>(*mc2);
  CHECK(mc2r.config().force == 0.002);
  CHECK(mc2r.steps() == 3);
  const int mc_steps = same_episode(mc, *mc2, discrete(3));
  CHECK(mc2r.steps() == 3 + mc_steps);
  PendulumConfig pc;
  pc.m = 2.0;
  Pendulum pe(pc);
  pe.set_state({0.5, 0.5}, 150);
  pe.set_objective(Objective::kOpposite);
  auto pe2 = pe.clone();
  const auto& pe2r = dynamic_cast<const Pendulum&>(*pe2);
  CHECK(pe2r.config().m == 2.0);
  CHECK(pe2r.steps() == 150);
  auto torque = [&rng](Environment& e) {
    const double u = 4.0 * e.observation().features[1];
    return e.step_continuous(&u, rng);
  };
  CHECK(same_episode(pe, *pe2, torque) == 50);
  CHECK(pe2r.state().theta_dot == pe.state().theta_dot);
}

// ---------------------------------------------------------------------------------------------
// Changed constants.

namespace {
// Steps until CartPole terminates from rest at theta = 0.05 under the given action pattern.
int cartpole_steps_to_failure(const CartPoleConfig& c, const std::vector<int>& pattern) {
  const CartPoleModel model(c);
  CartPoleState s{0.0, 0.0, 0.05, 0.0};
  for (int t = 1; t <= 10000; ++t) {
    const CartPoleStep r = cartpole_step(model, s, pattern[(t - 1) % pattern.size()]);
    s = r.state;
    if (r.terminated) return t;
  }
  return 10000;
}
}  // namespace

TEST_CASE("CartPole: a longer pole falls more slowly, stronger gravity faster") {
  CartPoleConfig base, longer, heavier;
  longer.length = 1.0;
  heavier.gravity = 20.0;
  // Pushing right all the time (the pole falls left) and alternating pushes (it falls right).
  const std::vector<int> push{1}, alternate{1, 0};
  CHECK(cartpole_steps_to_failure(longer, push) > cartpole_steps_to_failure(base, push));
  CHECK(cartpole_steps_to_failure(longer, alternate) > cartpole_steps_to_failure(base, alternate));
  CHECK(cartpole_steps_to_failure(heavier, alternate) < cartpole_steps_to_failure(base, alternate));
  // The pole's angular acceleration from theta = 0.1 at rest with no force (force_mag = 0)
  // scales as 1 / length: halved with twice the length (up to rounding).
  CartPoleConfig free_base, free_long;
  free_base.force_mag = 0.0;
  free_long.force_mag = 0.0;
  free_long.length = 1.0;
  const double a = cartpole_step(CartPoleModel(free_base), {0, 0, 0.1, 0}, 1).state.theta_dot;
  const double b = cartpole_step(CartPoleModel(free_long), {0, 0, 0.1, 0}, 1).state.theta_dot;
  CHECK(a > 0.0);
  CHECK(std::fabs(b - a / 2) <= 1e-15);
  // The environment uses its config.
  CartPole env(longer);
  env.set_state({0.0, 0.0, 0.1, 0.0});
  Rng rng(1);
  env.step(1, rng);
  CHECK(env.state().theta_dot ==
        cartpole_step(CartPoleModel(longer), {0, 0, 0.1, 0}, 1).state.theta_dot);
}

TEST_CASE("MountainCar: a force above gravity drives straight up the hill") {
  MountainCarConfig strong;
  strong.force = 0.003;
  for (const auto& [config, reaches] :
       {std::pair{MountainCarConfig{}, false}, std::pair{strong, true}}) {
    MountainCar env(config);
    env.set_state({-0.5, 0.0});
    Rng rng(1);
    StepResult r;
    do r = env.step(2, rng);
    while (!r.done);
    CHECK(r.win == reaches);
  }
}

TEST_CASE("Pendulum: gravity g and torque scale with m and l") {
  PendulumConfig no_gravity;
  no_gravity.g = 0.0;
  const PendulumStep still = pendulum_step(PendulumModel(no_gravity), {1.0, 0.0}, 0.0);
  CHECK(still.state.theta == 1.0);
  CHECK(still.state.theta_dot == 0.0);
  const PendulumStep falls = pendulum_step(PendulumModel(), {1.0, 0.0}, 0.0);
  CHECK(falls.state.theta_dot == 15.0 * std::sin(1.0) * 0.05);
  // m = 2 halves the torque's effect: 3 / (m l^2) = 1.5.
  PendulumConfig heavy;
  heavy.m = 2.0;
  heavy.g = 0.0;
  CHECK(pendulum_step(PendulumModel(heavy), {0.0, 0.0}, 1.0).state.theta_dot == 1.5 * 0.05);
  // g = 9.8, l = 2: 3 g / (2 l) = 7.35 (computed as 3 * 9.8 / 4).
  PendulumConfig earth;
  earth.g = 9.8;
  earth.l = 2.0;
  CHECK(PendulumModel(earth).gravity_coeff == 3 * 9.8 / (2 * 2.0));
  CHECK(PendulumModel(earth).torque_coeff == 3.0 / 4.0);
}

TEST_CASE("Acrobot: the masses and l1 change the motion; l2 does not (as in Gymnasium)") {
  const AcrobotState s{0.3, -0.4, 0.5, -0.6};
  const AcrobotStep base = acrobot_step(AcrobotModel(), s, 2);
  AcrobotConfig heavy, long1, long2;
  heavy.link_mass_2 = 2.0;
  long1.link_length_1 = 1.5;
  long2.link_length_2 = 1.5;
  CHECK(acrobot_step(AcrobotModel(heavy), s, 2).state.dtheta2 != base.state.dtheta2);
  CHECK(acrobot_step(AcrobotModel(long1), s, 2).state.dtheta2 != base.state.dtheta2);
  const AcrobotStep same = acrobot_step(AcrobotModel(long2), s, 2);
  CHECK(same.state.theta1 == base.state.theta1);
  CHECK(same.state.dtheta2 == base.state.dtheta2);
  CHECK(same.terminated == base.terminated);
  // With no torque and no velocity, hanging straight down is an equilibrium for any masses.
  for (const AcrobotConfig& c : {AcrobotConfig{}, heavy, long1}) {
    const AcrobotStep rest = acrobot_step(AcrobotModel(c), {0.0, 0.0, 0.0, 0.0}, 1);
    CHECK(std::fabs(rest.state.theta1) < 1e-15);
    CHECK(std::fabs(rest.state.dtheta2) < 1e-15);
  }
}
