// The Environment of a classic-control task, built from its pure dynamics (the free functions of
// cartpole.hpp, acrobot.hpp, mountain_car.hpp, pendulum.hpp): float32 observations as features,
// Gymnasium's termination and its time limit kept apart (truncated when the step count reaches
// max_episode_steps, also when that step terminates, as Gymnasium's TimeLimit does), win = the
// task's terminal success where it has one (Acrobot, MountainCar). Objective::kOpposite pays the
// negated reward. Stepping after done, or before the first reset or set_state, fails an internal
// check; so does a discrete step of a continuous task and the reverse, and a NaN action.
//
// Dyn (one per task) gives: Config (with max_episode_steps), Model (built from a Config, holds
// it as `config`), State, Obs (std::array<float, kObsSize>), kName, kActions (discrete; 0 for a
// continuous task), kActionDim and kActionLow/kActionHigh (continuous; 0 for a discrete task),
// kWins (termination is success),
// and static step(model, state, action), observe(state), start(rng), terminated(step).
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "engine/check.hpp"
#include "envs/environment.hpp"

namespace fedrl {

template <class Dyn>
class ControlEnv final : public Environment {
 public:
  using Config = typename Dyn::Config;
  using State = typename Dyn::State;
  explicit ControlEnv(const Config& config = {}) : model_(config) {
    obs_.features.assign(Dyn::kObsSize, 0.0f);
  }
  std::string name() const override { return Dyn::kName; }
  int num_actions() const override { return Dyn::kActions; }
  int action_dim() const override { return Dyn::kActionDim; }
  double action_low(int) const override { return Dyn::kActionLow; }
  double action_high(int) const override { return Dyn::kActionHigh; }
  int num_states() const override { return 0; }
  std::vector<int> feature_shape() const override { return {Dyn::kObsSize}; }
  void reset(Rng& rng) override { set_state(Dyn::start(rng)); }
  const Observation& observation() const override { return obs_; }
  StepResult step(int action, Rng&) override {
    FEDRL_CHECK(Dyn::kActions > 0 && "a continuous task: call step_continuous()");
    if constexpr (Dyn::kActions > 0) return apply(Dyn::step(model_, state_, action));
    return {};
  }
  StepResult step_continuous(const double* action, Rng&) override {
    FEDRL_CHECK(Dyn::kActions == 0 && "a discrete task: call step()");
    if constexpr (Dyn::kActions == 0) {
      for (int d = 0; d < Dyn::kActionDim; ++d) FEDRL_CHECK(!std::isnan(action[d]));
      return apply(Dyn::step(model_, state_, action[0]));
    }
    return {};
  }
  void set_objective(Objective o) override { objective_ = o; }
  std::unique_ptr<Environment> clone() const override {
    return std::make_unique<ControlEnv>(*this);
  }

  const Config& config() const { return model_.config; }
  const State& state() const { return state_; }
  // Starts an episode in state s (used as given) as if `steps` steps (in [0,
  // max_episode_steps)) had been taken.
  void set_state(const State& s, int steps = 0) {
    FEDRL_CHECK(steps >= 0 && steps < model_.config.max_episode_steps);
    state_ = s;
    steps_ = steps;
    ended_ = false;
    const auto o = Dyn::observe(s);
    std::copy(o.begin(), o.end(), obs_.features.begin());
  }
  // Steps taken in this episode.
  int steps() const { return steps_; }

 private:
  template <class Step>
  StepResult apply(const Step& r) {
    FEDRL_CHECK(!ended_ && "a step with no episode under way: call reset()");
    state_ = r.state;
    std::copy(r.obs.begin(), r.obs.end(), obs_.features.begin());
    ++steps_;
    const bool terminated = Dyn::terminated(r);
    StepResult out;
    out.reward = objective_ == Objective::kOpposite ? -r.reward : r.reward;
    out.truncated = steps_ == model_.config.max_episode_steps;
    out.done = terminated || out.truncated;
    out.win = Dyn::kWins && terminated;
    ended_ = out.done;
    return out;
  }

  typename Dyn::Model model_;
  Objective objective_ = Objective::kNormal;
  State state_;
  int steps_ = 0;
  bool ended_ = true;  // no episode under way: step() is not allowed
  Observation obs_;
};

}  // namespace fedrl
