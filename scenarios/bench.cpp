#include "scenarios/bench.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>

#include "agents/episode.hpp"
#include "agents/learner.hpp"
#include "engine/event_queue.hpp"
#include "engine/rng.hpp"
#include "engine/simulation.hpp"
#include "scenarios/environments.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {
namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int run_bench(bool quick) {
  const std::uint64_t n = quick ? 1'000'000 : 10'000'000;
  Rng rng(42);
  std::uint64_t checksum = 0;

  {  // Bulk: schedule n events at random times, then pop them all; twice on one queue (the
     // first pass pays for fresh memory, the second reuses the queue's blocks).
    EventQueue<std::uint32_t> q;
    for (int pass = 0; pass < 2; ++pass) {
      const Time base = static_cast<Time>(pass) * 1'000'000'000;
      const auto t0 = std::chrono::steady_clock::now();
      for (std::uint64_t i = 0; i < n; ++i)
        q.push(base + static_cast<Time>(rng.uniform_int(1'000'000'000)),
               static_cast<std::uint32_t>(i));
      while (!q.empty()) checksum += q.pop().payload;
      const double s = seconds_since(t0);
      fmt::print("event queue, bulk {} ({} schedules, then {} pops): {:.3f} s, {:.1f} M events/s\n",
                 pass == 0 ? "cold" : "warm", n, n, s, n / s / 1e6);
    }
  }
  {  // Hold model: 1000 pending events; each pop schedules one more at a later random time.
    EventQueue<std::uint32_t> q;
    for (int i = 0; i < 1000; ++i) q.push(static_cast<Time>(rng.uniform_int(1'000'000)), i);
    const auto t0 = std::chrono::steady_clock::now();
    for (std::uint64_t i = 0; i < n; ++i) {
      auto e = q.pop();
      checksum += e.payload;
      q.push(e.time + static_cast<Time>(rng.uniform_int(1'000'000)), e.payload);
    }
    const double s = seconds_since(t0);
    fmt::print("event queue, hold   (1000 pending, {} pop+schedule): {:.3f} s, {:.1f} M events/s\n",
               n, s, n / s / 1e6);
  }
  {  // The Simulation with handlers (std::function) in the hold model.
    Simulation sim;
    std::uint64_t fired = 0;
    const std::uint64_t target = n;
    Rng r2(7);
    std::function<void()> tick = [&]() {
      ++fired;
      if (fired + 1000 <= target)
        sim.schedule_in(static_cast<Time>(r2.uniform_int(1'000'000)), tick);
    };
    for (int i = 0; i < 1000; ++i)
      sim.schedule_at(static_cast<Time>(r2.uniform_int(1'000'000)), tick);
    const auto t0 = std::chrono::steady_clock::now();
    sim.run();
    const double s = seconds_since(t0);
    fmt::print("simulation, handlers (hold, {} events): {:.3f} s, {:.1f} M events/s\n", fired, s,
               fired / s / 1e6);
  }
  {  // The paper's GridWorld FedRL run (12 agents x 1000 episodes), best of 3.
    const std::string path = data_root() + "/scenarios/paper/gridworld-fedrl.toml";
    const Scenario sc = load_scenario(path, {});
    double best = 1e300;
    RunResult r;
    for (int rep = 0; rep < (quick ? 1 : 3); ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      r = run_scenario(sc);
      best = std::min(best, seconds_since(t0));
    }
    fmt::print(
        "paper GridWorld FedRL run ({} agents x {} episodes, {} events): {:.3f} s (best of {}), "
        "win ratio {:.3f}\n",
        sc.n_agents, sc.episodes, r.events, best, quick ? 1 : 3, r.win_ratio);
  }
  {  // AutoNav-lite: environment steps (random actions) and training steps (sampled episodes
     // with the CNN policy plus their REINFORCE/Adam update), agent 0 of the shipped scenario.
    const std::string path = data_root() + "/scenarios/paper/autonav-fedrl-none.toml";
    const Scenario sc = load_scenario(path, {});
    const long steps = quick ? 20'000 : 200'000;
    auto env = make_environment(sc, 0);
    Rng r3(3);
    env->reset(r3);
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < steps; ++i) {
      if (env->step(static_cast<int>(r3.uniform_int(25)), r3).done) env->reset(r3);
      checksum += static_cast<std::uint64_t>(env->observation().features[0] * 1000);
    }
    double s = seconds_since(t0);
    fmt::print("autonav environment ({}x{} depth image, random actions): {:.0f} steps/s\n",
               sc.autonav.image_width, sc.autonav.image_height, steps / s);
    auto policy = make_policy(sc, *env);
    Learner learner(sc.learner);
    long done = 0;
    const int episodes = quick ? 200 : 2000;
    t0 = std::chrono::steady_clock::now();
    for (int e = 0; e < episodes; ++e) {
      Trajectory traj;
      done += run_episode(*env, *policy, r3, false, sc.max_steps, &traj).steps;
      learner.update(*policy, traj);
    }
    s = seconds_since(t0);
    fmt::print(
        "autonav training ({} parameters, {} episodes, {} steps): {:.0f} steps/s, {:.2f} "
        "ms/episode\n",
        policy->num_params(), episodes, done, done / s, 1e3 * s / episodes);
  }
  fmt::print("(checksum {})\n", checksum);
  return 0;
}

}  // namespace fedrl
