#include "cli/bench.hpp"

#include <fmt/core.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>

#include "agents/episode.hpp"
#include "agents/learner.hpp"
#include "agents/policies.hpp"
#include "cli/bench_control.hpp"
#include "engine/event_queue.hpp"
#include "engine/process.hpp"
#include "engine/rng.hpp"
#include "engine/simulation.hpp"
#include "engine/workers.hpp"
#include "experiments/runner.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {
namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The best wall time of `reps` runs of sc; r: the last run's result.
double best_run_seconds(const Scenario& sc, int reps, RunResult& r) {
  double best = 1e300;
  for (int rep = 0; rep < reps; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    r = run_scenario(sc);
    best = std::min(best, seconds_since(t0));
  }
  return best;
}

// Each aggregator's time per round (the replies to all n participants) at n = 12, 100 and 1000
// on GridWorld's 324 parameters (normal draws), scope others and all; then the paper GridWorld
// run's wall time with each rule against the mean's.
void bench_aggregators(bool quick) {
  const std::vector<int> sizes = {12, 100, 1000};
  const double min_time = quick ? 0.02 : 0.2;  // repeat a round until this much time has passed
  Rng rng(11);
  fmt::print("aggregator time per round (all n replies, 324 parameters), ms:\n{:<18}", "rule");
  for (int n : sizes) fmt::print(" {:>12} {:>10}", fmt::format("n={} others", n), "all");
  fmt::print("\n");
  // A round allocates its n replies and the loop frees them: glibc's malloc (the sanitizer builds
  // use it) would hand the freed top of the heap back to the system after each round and fault it
  // in again (at n = 1000 that costs more than the mean itself). Keep up to 64 MB while this
  // section runs, then the default again (mimalloc keeps them anyway).
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
  std::vector<Params> x(sizes.back(), Params(324));
  for (auto& v : x)
    for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = rng.normal();
  for (const std::string& name : aggregator_names()) {
    fmt::print("{:<18}", name);
    for (int n : sizes) {
      AggInputs in;
      std::vector<int> targets;
      for (int i = 0; i < n; ++i) {
        in.push_back(AggInput{i, &x[static_cast<std::size_t>(i)]});
        targets.push_back(i);
      }
      const SmoothingWeights w = smoothing_weights("linear", 1000, 100, n);
      for (const char* scope : {"others", "all"}) {
        AggregatorConfig c;
        c.name = name;
        c.scope = scope;
        const auto agg = make_aggregator(c);
        // The previous round's replies live until the next are computed (as replies in flight
        // do), so the allocator reuses their memory instead of returning it to the system.
        std::vector<Reply> held;
        const auto t0 = std::chrono::steady_clock::now();
        int rounds = 0;
        double s = 0.0;
        do {
          std::vector<Reply> r = agg->replies(in, w, targets);
          held.swap(r);
          ++rounds;
          s = seconds_since(t0);
        } while (s < min_time);
        fmt::print(" {:>{}.3f}", 1e3 * s / rounds, scope[0] == 'o' ? 12 : 10);
        std::fflush(stdout);
      }
    }
    fmt::print("\n");
  }
  mallopt(M_TRIM_THRESHOLD, 128 << 10);
  const std::string path = data_root() + "/scenarios/paper/gridworld-fedrl.toml";
  fmt::print("paper GridWorld FedRL run with each rule (best of {}; win ratio):\n", quick ? 1 : 3);
  double mean_time = 0.0;
  for (const std::string& name : aggregator_names()) {
    for (const char* scope : {"others", "all"}) {
      const Scenario sc = load_scenario(
          path, {"defense.aggregator=" + name, std::string("defense.scope=") + scope});
      RunResult r;
      const double best = best_run_seconds(sc, quick ? 1 : 3, r);
      if (name == "mean" && scope[0] == 'o') mean_time = best;
      fmt::print("  {:<18} {:<6} {:.3f} s ({:.2f}x mean's), win ratio {:.3f}\n", name, scope, best,
                 best / mean_time, r.win_ratio);
    }
  }
}

// Resident memory of the process, in bytes (/proc/self/statm), whichever allocator serves it.
double resident_bytes() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

// One run at scale, in this process: GridWorld with n agents (the 12 mazes cycled, sync rounds,
// no evaluation episodes) on network `net` for `episodes` episodes. Prints the set-up time per
// agent (until the federation is built and its first events queued), the time per agent-episode
// after it (the rounds and the outputs in memory), and the peak growth of the resident memory per
// agent (sampled once a round).
void bench_case(const std::string& net, int n, int episodes) {
  const std::vector<std::string> set = {fmt::format("federation.n_agents={}", n),
                                        fmt::format("run.episodes={}", episodes),
                                        "network.model=" + net};
  Scenario sc = load_scenario(data_root() + "/scenarios/examples/bench-100000.toml", set);
  sc.threads = hardware_threads();  // as `fedrl run` by default
  const double base = resident_bytes();
  double peak = base;
  long begun = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto t1 = t0;
  // The set-up ends when the federation is built and its first events queued (the observer is
  // called then); the progress callback samples the memory once a round.
  const RunResult r = run_once(
      sc,
      [&](double) {
        if (++begun % n == 0) peak = std::max(peak, resident_bytes());
      },
      [&](Federation&) { t1 = std::chrono::steady_clock::now(); });
  const double total = seconds_since(t0);
  const double setup = std::chrono::duration<double>(t1 - t0).count();
  fmt::print(
      "  {:<8} n = {:>6}: {:7.3f} s; set-up {:6.1f} us per agent, then {:6.2f} us per "
      "agent-episode; peak resident {:6.0f} bytes per agent ({} events)\n",
      net, n, total, 1e6 * setup / n, 1e6 * (total - setup) / (static_cast<double>(n) * episodes),
      (peak - base) / n, r.events);
}

// Linear cost in n: bench_case at n = 1000, 10,000 and 100,000 (--quick: 1000 and 10,000, fewer
// episodes) on the ideal and the analytic network, each in a process of its own (so that its
// resident memory is its own), in the build `fedrl run` uses for such runs: fedrl-mimalloc where
// it is installed (runs of 10,000 agents or more; the smallest case too, to compare like with
// like), else this binary.
void bench_scale(bool quick) {
  const std::vector<int> sizes =
      quick ? std::vector<int>{1000, 10000} : std::vector<int>{1000, 10000, 100000};
  const int episodes = quick ? 3 : 10;
  std::string bin = sibling_program("fedrl-mimalloc");
  if (bin.empty()) bin = executable_path();
  fmt::print("GridWorld at scale ({} episodes, sync rounds, no evaluation; {}, {} threads):\n",
             episodes, bin.substr(bin.find_last_of('/') + 1), hardware_threads());
  for (const char* net : {"ideal", "analytic"}) {
    for (int n : sizes) {
      std::fflush(stdout);
      const ProcessResult r =
          run_process({bin, "bench-case", net, std::to_string(n), std::to_string(episodes)}, "");
      if (r.exit_code == 0)
        fmt::print("{}", r.out);
      else
        fmt::print("  {:<8} n = {:>6}: the run failed (exit code {})\n", net, n, r.exit_code);
      std::fflush(stdout);
    }
  }
}
}  // namespace

int run_bench_case(const std::vector<std::string>& args) {
  tie_to_parent();
  // Started by fedrl bench with values it chose; still, anything else is refused, not guessed.
  const auto whole = [](const std::string& a, int lo, int hi, int& v) {
    const auto [end, ec] = std::from_chars(a.data(), a.data() + a.size(), v);
    return ec == std::errc() && end == a.data() + a.size() && v >= lo && v <= hi;
  };
  int n = 0, episodes = 0;
  if (args.size() != 3 || (args[0] != "ideal" && args[0] != "analytic") ||
      !whole(args[1], 2, 100000, n) || !whole(args[2], 1, 1000000, episodes)) {
    fmt::print(stderr,
               "usage: fedrl bench-case ideal|analytic N EPISODES (N in [2, 100000], EPISODES "
               ">= 1; started by fedrl bench)\n");
    return 2;
  }
  bench_case(args[0], n, episodes);
  return 0;
}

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
    RunResult r;
    const double best = best_run_seconds(sc, quick ? 1 : 3, r);
    fmt::print(
        "paper GridWorld FedRL run ({} agents x {} episodes, {} events): {:.3f} s (best of {}), "
        "win ratio {:.3f}\n",
        sc.n_agents, sc.episodes, r.events, best, quick ? 1 : 3, r.win_ratio);
  }
  bench_scale(quick);
  bench_aggregators(quick);
  {  // AutoNav-lite: environment steps (random actions) and training steps (sampled episodes
     // with the CNN policy plus their REINFORCE/Adam update), agent 0 of the shipped scenario.
    const std::string path = data_root() + "/scenarios/paper/autonav-fedrl-none.toml";
    const Scenario sc = load_scenario(path, {});
    const long steps = quick ? 20'000 : 200'000;
    auto env = sc.task->make(0);
    Rng r3(3);
    env->reset(r3);
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < steps; ++i) {
      if (env->step(static_cast<int>(r3.uniform_int(25)), r3).done) env->reset(r3);
      checksum += static_cast<std::uint64_t>(env->observation().features[0] * 1000);
    }
    double s = seconds_since(t0);
    fmt::print("autonav environment ({}x{} depth image, random actions): {:.0f} steps/s\n",
               env->feature_shape()[2], env->feature_shape()[1], steps / s);
    auto policy = make_policy(sc.params, *env);
    Learner learner(sc.federation.learner);
    long done = 0;
    const int episodes = quick ? 200 : 2000;
    t0 = std::chrono::steady_clock::now();
    for (int e = 0; e < episodes; ++e) {
      Trajectory traj;
      done += run_episode(*env, *policy, r3, false, sc.max_steps(), &traj).steps;
      learner.update(*policy, traj);
    }
    s = seconds_since(t0);
    fmt::print(
        "autonav training ({} parameters, {} episodes, {} steps): {:.0f} steps/s, {:.2f} "
        "ms/episode\n",
        policy->num_params(), episodes, done, done / s, 1e3 * s / episodes);
  }
  bench_control(quick, checksum);
  fmt::print("(checksum {})\n", checksum);
  return 0;
}

}  // namespace fedrl
