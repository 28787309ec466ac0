// The fedrl command line: run scenarios, print the parameter reference, benchmark.
#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "analysis/summary.hpp"
#include "scenarios/bench.hpp"
#include "scenarios/files.hpp"
#include "scenarios/input_error.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/sweep.hpp"

namespace {

constexpr const char* kUsage =
    "usage: fedrl run SCENARIO [--set key=value]... [--seed N] [--out DIR] [--quiet]\n"
    "       fedrl sweep SWEEP [--jobs N] [--out DIR] [--quiet]\n"
    "       fedrl report DIR... [--out REPORT_DIR]   the paper's figures and tables (report.md)\n"
    "       fedrl explain [--markdown] print every scenario key with type, default, unit, meaning\n"
    "       fedrl bench [--quick]    event-queue rate, the paper GridWorld run's wall time,\n"
    "                                AutoNav environment and training steps/s\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reports progress on stderr once a run has taken more than two seconds of wall time.
class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), t0_(std::chrono::steady_clock::now()) {}
  void operator()(double f) {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    const double el = std::chrono::duration<double>(now - t0_).count();
    if (el < 2.0 || el - last_ < 1.0) return;
    last_ = el;
    const double left = f > 0 ? el * (1 - f) / f : 0.0;
    fmt::print(stderr, "fedrl: {:5.1f}% done, {:.0f} s elapsed, about {:.0f} s left\n", 100 * f, el,
               left);
  }

 private:
  bool quiet_;
  std::chrono::steady_clock::time_point t0_;
  double last_ = 0;
};

// The one positional argument of run and sweep: an unknown option or a second file is an error.
void take_file(const std::string& a, std::string& path, const char* what) {
  if (!a.empty() && a[0] == '-') throw UsageError("unknown option " + a);
  if (!path.empty())
    throw UsageError("more than one " + std::string(what) + " given (" + path + ", " + a + ")");
  path = a;
}

int cmd_run(const std::vector<std::string>& args) {
  std::string path, out;
  std::vector<std::string> overrides;
  bool quiet = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto need = [&](const char* what) -> const std::string& {
      if (i + 1 >= args.size()) throw UsageError(a + " needs " + what);
      return args[++i];
    };
    if (a == "--set") {
      overrides.push_back(need("key=value"));
    } else if (a.rfind("--set=", 0) == 0) {
      overrides.push_back(a.substr(6));
    } else if (a == "--seed") {
      const std::string& v = need("a seed");
      overrides.push_back("run.seed=" + v);
    } else if (a == "--out") {
      out = need("a directory");
    } else if (a == "--quiet") {
      quiet = true;
    } else {
      take_file(a, path, "scenario");
    }
  }
  if (path.empty()) throw UsageError("fedrl run needs a scenario file");
  const fedrl::Scenario s = fedrl::load_scenario(path, overrides);
  if (out.empty()) out = "runs/" + fedrl::file_stem(path);
  Progress progress(quiet);
  const fedrl::RunResult r = fedrl::run_scenario(s, [&](double f) { progress(f); });
  fedrl::write_outputs(out, s, r);

  int n_adv = static_cast<int>(s.adversaries.size());
  fmt::print("fedrl run {} (seed {})\n", path, s.seed);
  fmt::print("  {:<20} {} ({} adversarial)\n", "agents", s.n_agents, n_adv);
  fmt::print("  {:<20} {}\n", "episodes per agent", s.episodes);
  if (!r.mean_safe_flight) {  // GridWorld: win ratios; AutoNav reports the safe flight below
    fmt::print("  {:<20} {:.4f}\n", "win ratio", r.win_ratio);
    fmt::print("  {:<20} {:.4f}\n", "train win ratio", r.train_win_ratio);
    if (r.baseline_win_ratio)
      fmt::print("  {:<20} {:.4f}\n", "baseline win ratio", *r.baseline_win_ratio);
  }
  if (r.mean_safe_flight)
    fmt::print("  {:<20} {:.2f} m\n", "mean safe flight", *r.mean_safe_flight);
  if (r.baseline_mean_safe_flight)
    fmt::print("  {:<20} {:.2f} m\n", "baseline MSF", *r.baseline_mean_safe_flight);
  if (r.p_sa) fmt::print("  {:<20} {:.2f}%\n", "p_sa", 100 * *r.p_sa);
  fmt::print("  {:<20} {:.4f}\n", "consensus std", r.consensus_std);
  fmt::print("  {:<20} {:.3f} s\n", "simulated time", r.sim_time_seconds);
  if (r.mean_round_period_seconds)
    fmt::print("  {:<20} {:.4f} s\n", "mean round period", *r.mean_round_period_seconds);
  if (r.time_to_target_seconds)
    fmt::print("  {:<20} {:.3f} s (episode {})\n", "time to target WR", *r.time_to_target_seconds,
               *r.episode_at_target);
  if (r.retransmissions > 0 || r.lost > 0)
    fmt::print("  {:<20} {} retransmissions, {} lost\n", "network", r.retransmissions, r.lost);
  if (r.coma && !r.detection_adversaries.empty()) {
    for (const auto& d : r.detection_adversaries) {
      if (d.flagged_from_episode)
        fmt::print("  {:<20} agent {} flagged from episode {} (latency {} episodes, {:.3f} s)\n",
                   "detection", d.agent, *d.flagged_from_episode, *d.latency_episodes,
                   *d.latency_seconds);
      else
        fmt::print("  {:<20} agent {} not flagged at the end\n", "detection", d.agent);
    }
  }
  if (r.coma) {
    int at_end = 0;
    for (const auto& h : r.detection_honest) at_end += h.flagged_at_end ? 1 : 0;
    fmt::print("  {:<20} {} honest agents flagged at the end\n", "false positives", at_end);
  }
  fmt::print("  {:<20} {:.3f} s\n", "wall time", r.wall_seconds);
  fmt::print("  {:<20} {} events, {} messages, {} bytes\n", "counts", r.events, r.messages,
             r.bytes);
  fmt::print("  {:<20} {}\n", "fingerprint", r.fingerprint);
  fmt::print("  {:<20} {}/summary.json, {}/episodes.csv\n", "outputs", out, out);
  return 0;
}

int cmd_sweep(const std::vector<std::string>& args) {
  std::string path;
  fedrl::SweepOptions opt;
  opt.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto need = [&](const char* what) -> const std::string& {
      if (i + 1 >= args.size()) throw UsageError(a + " needs " + what);
      return args[++i];
    };
    if (a == "--jobs") {
      const std::string& v = need("a number");
      char* end = nullptr;
      const long j = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || j < 1 || j > 256)
        throw UsageError("--jobs: expected an integer in [1, 256], found '" + v + "'");
      opt.jobs = static_cast<int>(j);
    } else if (a == "--out") {
      opt.out = need("a directory");
    } else if (a == "--quiet") {
      opt.quiet = true;
    } else {
      take_file(a, path, "sweep file");
    }
  }
  if (path.empty()) throw UsageError("fedrl sweep needs a sweep file");
  const fedrl::SweepPlan plan = fedrl::load_sweep(path);
  if (opt.out.empty()) opt.out = "runs/" + fedrl::file_stem(path);
  fedrl::run_sweep(plan, opt);
  return 0;
}

// Runs analysis/report.py with the system python (which has matplotlib and numpy) over run and
// sweep directories; its exit code is ours.
int cmd_report(const std::vector<std::string>& args) {
  std::string out = "report";
  std::vector<std::string> dirs;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--out") {
      if (i + 1 >= args.size()) throw UsageError("--out needs a directory");
      out = args[++i];
    } else if (!args[i].empty() && args[i][0] == '-') {
      throw UsageError("unknown option " + args[i]);
    } else {
      dirs.push_back(args[i]);
    }
  }
  if (dirs.empty()) throw UsageError("fedrl report needs run or sweep directories");
  const std::string python = "/usr/bin/python3";
  const std::string script = fedrl::data_root() + "/analysis/report.py";
  if (access(script.c_str(), R_OK) != 0)
    throw fedrl::InputError("report script not found: " + script + " (set FEDRL_DATA)");
  std::vector<std::string> argv_s = {python, script};
  argv_s.insert(argv_s.end(), dirs.begin(), dirs.end());
  argv_s.insert(argv_s.end(), {"--out", out});
  std::vector<char*> argv_c;
  for (auto& a : argv_s) argv_c.push_back(a.data());
  argv_c.push_back(nullptr);
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    execv(python.c_str(), argv_c.data());
    fmt::print(stderr, "fedrl: cannot run {}: {}\n", python, std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) throw std::runtime_error("waitpid failed");
  const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  if (rc == 0)
    fmt::print("fedrl report: {}/report.md\n", out);
  else
    fmt::print(stderr, "fedrl report: report.py failed (exit {})\n", rc);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::fputs(kUsage, args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  try {
    if (cmd == "run") return cmd_run(args);
    if (cmd == "sweep") return cmd_sweep(args);
    if (cmd == "report") return cmd_report(args);
    if (cmd == "explain") {
      const bool md = !args.empty() && args[0] == "--markdown";
      std::fputs(md ? fedrl::explain_params_markdown().c_str() : fedrl::explain_params().c_str(),
                 stdout);
      return 0;
    }
    if (cmd == "bench") return fedrl::run_bench(args);
    throw UsageError("unknown command '" + cmd + "'");
  } catch (const UsageError& e) {
    fmt::print(stderr, "fedrl: {}\n{}", e.what(), kUsage);
    return 2;
  } catch (const fedrl::InputError& e) {
    fmt::print(stderr, "fedrl: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "fedrl: error: {}\n", e.what());
    return 1;
  }
}
