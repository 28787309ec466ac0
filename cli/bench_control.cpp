// `fedrl bench`'s control-task cases (bench_control.hpp): environment steps per second on one core
// for each task under a uniform random policy and under the MLP policy (FedPG-BR's CartPole net,
// the shipped Pendulum net), and the whole shipped CartPole MT-FedRL run.
#include "cli/bench_control.hpp"

#include <fmt/core.h>

#include <chrono>
#include <cstdint>

#include "agents/episode.hpp"
#include "agents/policies.hpp"
#include "engine/rng.hpp"
#include "envs/task.hpp"
#include "experiments/runner.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {
namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Steps per second of `env` under uniform random actions, resets at episode ends included.
double random_rate(Environment& env, long steps, std::uint64_t& checksum) {
  Rng rng(5);
  const int actions = env.num_actions();
  const double lo = env.action_dim() > 0 ? env.action_low(0) : 0.0;
  const double hi = env.action_dim() > 0 ? env.action_high(0) : 0.0;
  env.reset(rng);
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < steps; ++i) {
    StepResult r;
    if (actions > 0) {
      r = env.step(static_cast<int>(rng.uniform_int(static_cast<std::uint64_t>(actions))), rng);
    } else {
      const double a = rng.uniform(lo, hi);
      r = env.step_continuous(&a, rng);
    }
    if (r.done) env.reset(rng);
    checksum += static_cast<std::uint64_t>(r.reward * 8);
  }
  return static_cast<double>(steps) / seconds_since(t0);
}

// Steps per second of whole episodes with the MLP acting (its forward pass at every step).
double policy_rate(Environment& env, const Policy& policy, long steps, std::uint64_t& checksum) {
  Rng rng(6);
  long done = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (done < steps) {
    const EpisodeOutcome o = run_episode(env, policy, rng, false, 1 << 30, nullptr);
    done += o.steps;
    checksum += static_cast<std::uint64_t>(o.total_reward);
  }
  return static_cast<double>(done) / seconds_since(t0);
}
}  // namespace

void bench_control(bool quick, std::uint64_t& checksum) {
  const long steps = quick ? 2'000'000 : 20'000'000;
  fmt::print("control tasks, one core: environment steps/s (random actions; MLP acting)\n");
  for (const std::string kind : {"cartpole", "acrobot", "mountain_car", "pendulum"}) {
    ParamSet p = default_params();
    p.set("env.kind", kind);
    if (kind == "pendulum") {  // the shipped Pendulum policy (scenarios/control)
      p.set("policy.hidden", std::vector<std::int64_t>{64, 64});
      p.set("policy.activation", std::string("tanh"));
      p.set("policy.output_tanh", false);
    }
    const auto task = make_task(kind, TaskConfig{p, 1, 1});
    auto env = task->make(0);
    const double random = random_rate(*env, steps, checksum);
    const auto policy = make_policy(p, *env);
    const double mlp = policy_rate(*env, *policy, steps / 20, checksum);
    fmt::print(
        "  {:<13} {:>7.2f} M steps/s random, {:>6.2f} M steps/s with the MLP ({} parameters)\n",
        kind, random / 1e6, mlp / 1e6, policy->num_params());
  }
  const std::string path = data_root() + "/scenarios/control/cartpole-fedrl.toml";
  Scenario sc =
      load_scenario(path, quick ? std::vector<std::string>{"run.episodes=31", "run.baseline=false"}
                                : std::vector<std::string>{"run.baseline=false"});
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r = run_scenario(sc);
  fmt::print(
      "CartPole MT-FedRL run (scenarios/control/cartpole-fedrl.toml, {} agents x {} rounds "
      "of {} episodes, one thread): {:.2f} s, greedy return {:.1f}\n",
      sc.n_agents, sc.episodes, sc.federation.learner.batch, seconds_since(t0), r.eval_return);
}

}  // namespace fedrl
