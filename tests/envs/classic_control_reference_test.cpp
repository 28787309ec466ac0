// The classic-control tasks (SPEC section 12) against Gymnasium's reference trajectories
// (tests/data/classic_control/, README.md there): step by step from each recorded state, and
// free-running from each episode's initial state.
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

#include "engine/csv.hpp"
#include "engine/rng.hpp"
#include "envs/classic_control/acrobot.hpp"
#include "envs/classic_control/cartpole.hpp"
#include "envs/classic_control/mountain_car.hpp"
#include "envs/classic_control/pendulum.hpp"

#ifndef FEDRL_TEST_DATA_DIR
#error "FEDRL_TEST_DATA_DIR must name tests/data (the reference CSV files are in classic_control/)"
#endif

using namespace fedrl;

namespace {
constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// The reference files: episode, t, action, state_*, obs_*, reward, terminated, truncated.

struct Row {
  int episode = 0;
  int t = 0;
  double action = 0.0;  // NaN on the reset row
  std::vector<double> state;
  std::vector<float> obs;
  double reward = 0.0;  // NaN on the reset row
  bool terminated = false;
  bool truncated = false;
};

using Episode = std::vector<Row>;

double parse_double(const std::string& field) {
  if (field.empty()) return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(field.c_str(), &end);
  REQUIRE_MESSAGE(*end == '\0', "not a number: '" << field << "'");
  return v;
}

std::vector<std::string> split(const std::string& line) { return split_csv_line(line); }

// The file's rows grouped by episode (contiguous, in order), with the sizes the header names.
std::vector<Episode> read_reference(const std::string& file, int n_state, int n_obs) {
  const std::string path = std::string(FEDRL_TEST_DATA_DIR) + "/classic_control/" + file;
  std::ifstream in(path);
  REQUIRE_MESSAGE(in.good(), "cannot open " << path);
  std::string line;
  REQUIRE(std::getline(in, line));
  const std::vector<std::string> header = split(line);
  REQUIRE(static_cast<int>(header.size()) == 3 + n_state + n_obs + 3);
  REQUIRE(header[3] == "state_0");
  REQUIRE(header[3 + n_state] == "obs_0");
  std::vector<Episode> episodes;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> f = split(line);
    REQUIRE(f.size() == header.size());
    Row r;
    r.episode = std::stoi(f[0]);
    r.t = std::stoi(f[1]);
    r.action = parse_double(f[2]);
    for (int i = 0; i < n_state; ++i) r.state.push_back(parse_double(f[3 + i]));
    for (int i = 0; i < n_obs; ++i) {
      const double v = parse_double(f[3 + n_state + i]);
      REQUIRE(static_cast<double>(static_cast<float>(v)) == v);  // a float32 value
      r.obs.push_back(static_cast<float>(v));
    }
    r.reward = parse_double(f[3 + n_state + n_obs]);
    r.terminated = f[4 + n_state + n_obs] == "1";
    r.truncated = f[5 + n_state + n_obs] == "1";
    if (r.t == 0) {
      REQUIRE(r.episode == static_cast<int>(episodes.size()));
      episodes.emplace_back();
    }
    REQUIRE(!episodes.empty());
    REQUIRE(r.episode == static_cast<int>(episodes.size()) - 1);
    REQUIRE(r.t == static_cast<int>(episodes.back().size()));
    episodes.back().push_back(std::move(r));
  }
  return episodes;
}

// ---------------------------------------------------------------------------------------------
// The README's tolerances.

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// |a - b| <= tol max(1, |b|); for an angle the difference is taken modulo 2 pi.
bool close(double a, double b, double tol, bool angle) {
  double d = a - b;
  if (angle) d = std::remainder(d, 2 * kPi);
  return std::fabs(d) <= tol * std::max(1.0, std::fabs(b));
}

bool within_one_ulp(float a, float b) { return a == b || std::nextafter(a, b) == b; }

// What one port row is compared with.
struct Got {
  std::vector<double> state;
  std::vector<float> obs;
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
};

struct Comparison {
  bool within = true;          // every value within the tolerances, the flags equal
  bool identical = true;       // every value the same bits, the flags equal
  double max_state_dev = 0.0;  // the largest |a - b| / max(1, |b|) over the state components
  std::string what;            // the first value out of tolerance
};

struct Tolerance {
  double state;
  std::vector<bool> angle;  // per state component
  double reward;            // 0: exact
};

Comparison compare(const Got& got, const Row& row, const Tolerance& tol) {
  Comparison c;
  std::ostringstream what;
  what.precision(17);
  auto fail = [&](const std::string& name, double a, double b) {
    if (c.within) what << "t = " << row.t << ": " << name << " " << a << " vs " << b;
    c.within = false;
  };
  for (std::size_t i = 0; i < row.state.size(); ++i) {
    const double a = got.state[i], b = row.state[i];
    double d = a - b;
    if (tol.angle[i]) d = std::remainder(d, 2 * kPi);
    c.max_state_dev = std::max(c.max_state_dev, std::fabs(d) / std::max(1.0, std::fabs(b)));
    if (!same_bits(a, b)) c.identical = false;
    if (!close(a, b, tol.state, tol.angle[i])) fail("state_" + std::to_string(i), a, b);
  }
  for (std::size_t i = 0; i < row.obs.size(); ++i) {
    if (got.obs[i] != row.obs[i] || std::signbit(got.obs[i]) != std::signbit(row.obs[i]))
      c.identical = false;
    if (!within_one_ulp(got.obs[i], row.obs[i]))
      fail("obs_" + std::to_string(i), got.obs[i], row.obs[i]);
  }
  if (row.t > 0) {
    if (!same_bits(got.reward, row.reward)) c.identical = false;
    const bool ok = tol.reward == 0.0 ? got.reward == row.reward
                                      : close(got.reward, row.reward, tol.reward, false);
    if (!ok) fail("reward", got.reward, row.reward);
  }
  if (got.terminated != row.terminated) fail("terminated", got.terminated, row.terminated);
  if (got.truncated != row.truncated) fail("truncated", got.truncated, row.truncated);
  if (!c.within) c.identical = false;
  c.what = what.str();
  return c;
}

// ---------------------------------------------------------------------------------------------
// Each task as the generic checks see it.

struct CartPoleTask {
  using Env = CartPole;
  using State = CartPoleState;
  static constexpr const char* kFile = "CartPole-v1.csv";
  static constexpr int kStateSize = 4, kObsSize = 4;
  static Tolerance tolerance() { return {1e-12, {false, false, false, false}, 0.0}; }
  static State state_of(const std::vector<double>& v) { return {v[0], v[1], v[2], v[3]}; }
  static std::vector<double> values(const State& s) { return {s.x, s.x_dot, s.theta, s.theta_dot}; }
  static int action_of(const Row& r) {
    REQUIRE((r.action == 0.0 || r.action == 1.0));
    return static_cast<int>(r.action);
  }
  static Got free_step(const State& s, const Row& r) {
    static const CartPoleModel model;
    const CartPoleStep st = cartpole_step(model, s, action_of(r));
    return {values(st.state), {st.obs.begin(), st.obs.end()}, st.reward, st.terminated, false};
  }
  static StepResult env_step(Env& env, const Row& r) {
    Rng rng(0);
    return env.step(action_of(r), rng);
  }
  static bool terminated(const State& s) { return cartpole_terminated(s); }
  static bool win_of(bool /*terminated*/) { return false; }
  static std::vector<float> observe(const State& s) {
    const CartPoleObs o = cartpole_observe(s);
    return {o.begin(), o.end()};
  }
};

struct AcrobotTask {
  using Env = Acrobot;
  using State = AcrobotState;
  static constexpr const char* kFile = "Acrobot-v1.csv";
  static constexpr int kStateSize = 4, kObsSize = 6;
  static Tolerance tolerance() { return {1e-10, {true, true, false, false}, 0.0}; }
  static State state_of(const std::vector<double>& v) { return {v[0], v[1], v[2], v[3]}; }
  static std::vector<double> values(const State& s) {
    return {s.theta1, s.theta2, s.dtheta1, s.dtheta2};
  }
  static int action_of(const Row& r) {
    REQUIRE((r.action == 0.0 || r.action == 1.0 || r.action == 2.0));
    return static_cast<int>(r.action);
  }
  static Got free_step(const State& s, const Row& r) {
    static const AcrobotModel model;
    const AcrobotStep st = acrobot_step(model, s, action_of(r));
    return {values(st.state), {st.obs.begin(), st.obs.end()}, st.reward, st.terminated, false};
  }
  static StepResult env_step(Env& env, const Row& r) {
    Rng rng(0);
    return env.step(action_of(r), rng);
  }
  static bool terminated(const State& s) { return acrobot_terminated(s); }
  static bool win_of(bool terminated) { return terminated; }
  static std::vector<float> observe(const State& s) {
    const AcrobotObs o = acrobot_observe(s);
    return {o.begin(), o.end()};
  }
};

struct MountainCarTask {
  using Env = MountainCar;
  using State = MountainCarState;
  static constexpr const char* kFile = "MountainCar-v0.csv";
  static constexpr int kStateSize = 2, kObsSize = 2;
  static Tolerance tolerance() { return {1e-12, {false, false}, 0.0}; }
  static State state_of(const std::vector<double>& v) { return {v[0], v[1]}; }
  static std::vector<double> values(const State& s) { return {s.position, s.velocity}; }
  static int action_of(const Row& r) {
    REQUIRE((r.action == 0.0 || r.action == 1.0 || r.action == 2.0));
    return static_cast<int>(r.action);
  }
  static Got free_step(const State& s, const Row& r) {
    static const MountainCarModel model;
    const MountainCarStep st = mountain_car_step(model, s, action_of(r));
    return {values(st.state), {st.obs.begin(), st.obs.end()}, st.reward, st.terminated, false};
  }
  static StepResult env_step(Env& env, const Row& r) {
    Rng rng(0);
    return env.step(action_of(r), rng);
  }
  static bool terminated(const State& s) { return mountain_car_terminated(s); }
  static bool win_of(bool terminated) { return terminated; }
  static std::vector<float> observe(const State& s) {
    const MountainCarObs o = mountain_car_observe(s);
    return {o.begin(), o.end()};
  }
};

struct PendulumTask {
  using Env = Pendulum;
  using State = PendulumState;
  static constexpr const char* kFile = "Pendulum-v1.csv";
  static constexpr int kStateSize = 2, kObsSize = 3;
  static Tolerance tolerance() { return {1e-12, {false, false}, 1e-12}; }
  static State state_of(const std::vector<double>& v) { return {v[0], v[1]}; }
  static std::vector<double> values(const State& s) { return {s.theta, s.theta_dot}; }
  static Got free_step(const State& s, const Row& r) {
    static const PendulumModel model;
    REQUIRE(std::isfinite(r.action));
    const PendulumStep st = pendulum_step(model, s, r.action);
    return {values(st.state), {st.obs.begin(), st.obs.end()}, st.reward, false, false};
  }
  static StepResult env_step(Env& env, const Row& r) {
    Rng rng(0);
    return env.step_continuous(&r.action, rng);
  }
  static bool terminated(const State& /*s*/) { return false; }
  static bool win_of(bool /*terminated*/) { return false; }
  static std::vector<float> observe(const State& s) {
    const PendulumObs o = pendulum_observe(s);
    return {o.begin(), o.end()};
  }
};

// Each file is read once.
template <class Task>
const std::vector<Episode>& reference() {
  static const std::vector<Episode> episodes =
      read_reference(Task::kFile, Task::kStateSize, Task::kObsSize);
  return episodes;
}

// The Environment's view of a step, as a Got: terminated is not a StepResult field, so it is
// read off as done and not truncated; when both flags are set, from the state the step left.
template <class Task>
Got got_from_env(const typename Task::Env& env, const StepResult& r) {
  Got g;
  g.state = Task::values(env.state());
  g.obs = env.observation().features;
  g.reward = r.reward;
  g.truncated = r.truncated;
  g.terminated = r.truncated ? Task::terminated(env.state()) : r.done;
  return g;
}

// Every row t >= 1 from the recorded state of row t - 1: the free step function, and the
// Environment put in that state with t - 1 steps taken.
template <class Task>
void check_step_by_step() {
  const std::vector<Episode>& episodes = reference<Task>();
  const Tolerance tol = Task::tolerance();
  int rows = 0, identical = 0, env_identical = 0;
  double max_dev = 0.0;
  typename Task::Env env;
  for (const Episode& ep : episodes) {
    int bad = 0;
    std::string first;
    for (std::size_t t = 1; t < ep.size(); ++t) {
      const Row& row = ep[t];
      const typename Task::State prev = Task::state_of(ep[t - 1].state);
      Got got = Task::free_step(prev, row);
      got.truncated = row.t == env.config().max_episode_steps;
      const Comparison c = compare(got, row, tol);

      env.set_state(prev, static_cast<int>(t) - 1);
      const StepResult r = Task::env_step(env, row);
      const Comparison ce = compare(got_from_env<Task>(env, r), row, tol);
      const bool flags_ok =
          r.done == (row.terminated || row.truncated) && r.win == Task::win_of(row.terminated);

      ++rows;
      identical += c.identical;
      env_identical += ce.identical;
      max_dev = std::max(max_dev, c.max_state_dev);
      if (!c.within || !ce.within || !flags_ok) {
        if (bad++ == 0)
          first = !c.within ? c.what : !ce.within ? "Environment: " + ce.what : "done or win";
      }
    }
    CHECK_MESSAGE(bad == 0, std::string(Task::kFile) << " episode " << ep[0].episode << ": " << bad
                                                     << " rows out of tolerance, first " << first);
  }
  MESSAGE(std::string(Task::kFile) << " step by step: " << identical << " of " << rows
                                   << " rows bit-identical (Environment: " << env_identical
                                   << "), largest state deviation " << max_dev);
  CHECK(identical == rows);
  CHECK(env_identical == rows);
}

// Each episode from its t = 0 state with the recorded actions, through the Environment.
template <class Task>
void check_free_running() {
  const std::vector<Episode>& episodes = reference<Task>();
  const Tolerance tol = Task::tolerance();
  int rows = 0, identical = 0;
  double max_dev = 0.0;
  typename Task::Env env;
  for (const Episode& ep : episodes) {
    env.set_state(Task::state_of(ep[0].state));
    int bad = 0, ep_identical = 0;
    std::string first;
    for (std::size_t t = 1; t < ep.size(); ++t) {
      const Row& row = ep[t];
      const StepResult r = Task::env_step(env, row);
      const Comparison c = compare(got_from_env<Task>(env, r), row, tol);
      const bool flags_ok = r.done == (row.terminated || row.truncated) &&
                            r.win == Task::win_of(row.terminated) &&
                            Task::terminated(env.state()) == row.terminated;
      ++rows;
      ep_identical += c.identical;
      max_dev = std::max(max_dev, c.max_state_dev);
      if (!c.within || !flags_ok) {
        if (bad++ == 0) first = !c.within ? c.what : "done, win or terminated";
      }
      if (r.done && t + 1 < ep.size()) {  // the episode ended early: no more steps to take
        if (bad++ == 0) first = "t = " + std::to_string(row.t) + ": done before the last row";
        break;
      }
    }
    identical += ep_identical;
    CHECK(env.steps() == static_cast<int>(ep.size()) - 1);
    CHECK_MESSAGE(bad == 0, std::string(Task::kFile) << " episode " << ep[0].episode << ": " << bad
                                                     << " rows out of tolerance, first " << first);
    CHECK_MESSAGE(ep_identical == static_cast<int>(ep.size()) - 1,
                  std::string(Task::kFile) << " episode " << ep[0].episode << ": "
                                           << static_cast<int>(ep.size()) - 1 - ep_identical
                                           << " rows not bit-identical");
  }
  MESSAGE(std::string(Task::kFile) << " free-running: " << identical << " of " << rows
                                   << " rows bit-identical, largest state deviation " << max_dev);
}

// Row t = 0: the observation reset() returns, from the initial state.
template <class Task>
void check_reset_observation() {
  const std::vector<Episode>& episodes = reference<Task>();
  typename Task::Env env;
  int exact = 0;
  for (const Episode& ep : episodes) {
    const Row& row = ep[0];
    const typename Task::State s = Task::state_of(row.state);
    env.set_state(s);
    const std::vector<float> obs = Task::observe(s);
    CHECK(env.observation().features == obs);
    bool same = true;
    for (int i = 0; i < Task::kObsSize; ++i) {
      CHECK(within_one_ulp(obs[i], row.obs[i]));
      same = same && obs[i] == row.obs[i];
    }
    exact += same;
  }
  MESSAGE(std::string(Task::kFile)
          << " reset observations: " << exact << " of " << episodes.size() << " exact");
  CHECK(exact == static_cast<int>(episodes.size()));
}

}  // namespace

// ---------------------------------------------------------------------------------------------

TEST_CASE("reference files: the episodes and events their README lists") {
  const auto& cp = reference<CartPoleTask>();
  const auto& ac = reference<AcrobotTask>();
  const auto& mc = reference<MountainCarTask>();
  const auto& pe = reference<PendulumTask>();
  auto steps = [](const std::vector<Episode>& eps) {
    std::size_t n = 0;
    for (const Episode& e : eps) n += e.size() - 1;
    return n;
  };
  CHECK(cp.size() == 24);
  CHECK(ac.size() == 20);
  CHECK(mc.size() == 22);
  CHECK(pe.size() == 20);
  CHECK(steps(cp) == 1378);
  CHECK(steps(ac) == 9915);
  CHECK(steps(mc) == 4291);
  CHECK(steps(pe) == 4000);
  // Every episode ends at its last row, at the first flag.
  for (const auto* eps : {&cp, &ac, &mc, &pe}) {
    for (const Episode& e : *eps) {
      for (std::size_t t = 1; t + 1 < e.size(); ++t) CHECK((!e[t].terminated && !e[t].truncated));
      CHECK((e.back().terminated || e.back().truncated));
    }
  }
}

TEST_CASE("CartPole matches the reference step by step") { check_step_by_step<CartPoleTask>(); }
TEST_CASE("Acrobot matches the reference step by step") { check_step_by_step<AcrobotTask>(); }
TEST_CASE("MountainCar matches the reference step by step") {
  check_step_by_step<MountainCarTask>();
}
TEST_CASE("Pendulum matches the reference step by step") { check_step_by_step<PendulumTask>(); }

TEST_CASE("CartPole replays the reference free-running, bit for bit") {
  check_free_running<CartPoleTask>();
}
TEST_CASE("Acrobot replays the reference free-running, bit for bit") {
  check_free_running<AcrobotTask>();
}
TEST_CASE("MountainCar replays the reference free-running, bit for bit") {
  check_free_running<MountainCarTask>();
}
TEST_CASE("Pendulum replays the reference free-running, bit for bit") {
  check_free_running<PendulumTask>();
}

TEST_CASE("reset observations match the reference") {
  check_reset_observation<CartPoleTask>();
  check_reset_observation<AcrobotTask>();
  check_reset_observation<MountainCarTask>();
  check_reset_observation<PendulumTask>();
}
