// The fedrl command line: run scenarios and sweeps, write the report, print the parameter
// reference, benchmark. Options are parsed by scenarios/command_line (Boost.Program_options).
#include <fmt/core.h>
#if FEDRL_MIMALLOC
#include <mimalloc.h>
#endif
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <limits>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "cli/bench.hpp"
#include "cli/command_line.hpp"
#include "cli/worker.hpp"
#include "engine/files.hpp"
#include "engine/fingerprint.hpp"
#include "engine/input_error.hpp"
#include "engine/process.hpp"
#include "engine/workers.hpp"
#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
#include "experiments/sweep.hpp"
#include "experiments/worker_client.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace {

using fedrl::CommandLine;
using fedrl::UsageError;

// The command line as given, for handing a run to fedrl-mimalloc unchanged.
std::vector<std::string> g_argv;

// Runs of at least this many agents, on any network model but simgrid, run in fedrl-mimalloc:
// the same program linked with mimalloc on 2 MiB pages, which serves a federation's many
// blocks of a few kB well: 100,000 agents x 100 episodes take about half the time they take
// under glibc's malloc (docs/benchmarks.md).
// Smaller runs stay here: mimalloc costs a process about 1.5 ms more to start. simgrid runs stay
// here too: under mimalloc SimGrid's actor stacks are cleared in full (calloc), 5 GB at 10,000
// agents.
constexpr int kLargeRunAgents = 10000;

// Replaces this process with fedrl-mimalloc given the same command line, unless
// FEDRL_ALLOCATOR=glibc; returns (the run goes on here) if that program is not installed.
void run_in_large_build(bool quiet) {
#if !FEDRL_MIMALLOC
  const char* want = std::getenv("FEDRL_ALLOCATOR");
  if (want != nullptr && std::string(want) == "glibc") return;
  const std::string bin = fedrl::sibling_program("fedrl-mimalloc");
  if (bin.empty()) {
    if (!quiet)
      fmt::print(stderr,
                 "fedrl: fedrl-mimalloc is not installed; this large run goes on with "
                 "glibc's malloc (slower)\n");
    return;
  }
  std::vector<std::string> argv = g_argv;
  argv[0] = bin;
  std::fflush(nullptr);
  fedrl::replace_process(argv);
  fmt::print(stderr, "fedrl: cannot start {} ({}); the run goes on here\n", bin,
             std::strerror(errno));
#else
  (void)quiet;
#endif
}

// Each command's usage line and what it does: its --help and fedrl --help.
struct CommandInfo {
  const char* name;
  const char* synopsis;
  const char* about;
};
// `about` is one line of at most 72 characters.
constexpr CommandInfo kRun = {
    "run", "fedrl run SCENARIO [--set key=value]... [--seed N] [--out DIR] [--jobs N] [--quiet]",
    "run a scenario: DIR/summary.json, episodes.csv and a summary table"};
constexpr CommandInfo kSweep = {
    "sweep", "fedrl sweep SWEEP [--jobs N] [--shard I/N] [--merge | --list] [--out DIR] [--quiet]",
    "run a sweep's configurations x seeds: DIR/results.csv and aggregate.csv"};
constexpr CommandInfo kReport = {"report", "fedrl report DIR... [--out REPORT_DIR]",
                                 "the paper's figures and tables from run and sweep directories"};
constexpr CommandInfo kExplain = {
    "explain", "fedrl explain [--markdown]",
    "print every scenario key with type, default, unit, meaning, accepted values"};
constexpr CommandInfo kBench = {
    "bench", "fedrl bench [--quick]",
    "event-queue rates, the paper GridWorld run's wall time, AutoNav steps/s"};
constexpr CommandInfo kCommands[] = {kRun, kSweep, kReport, kExplain, kBench};

CommandLine command_line(const CommandInfo& c) { return CommandLine(c.name, c.synopsis, c.about); }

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

// --jobs N (1 to 256), by default the number of cores.
int jobs_option(const CommandLine& cl) {
  return cl.has("jobs") ? static_cast<int>(cl.integer("jobs", 1, 256)) : fedrl::hardware_threads();
}

int cmd_run(const std::vector<std::string>& args) {
  CommandLine cl = command_line(kRun);
  cl.values("set", "key=value", "key=value",
            "override a scenario key (the value in TOML syntax; a bare word is a string); "
            "repeatable")
      .value("seed", "N", "a seed", "set run.seed (after every --set)")
      .value("out", "DIR", "a directory", "output directory (default: runs/<scenario name>)")
      .value("jobs", "N", "a number",
             "threads for the agents' episodes (default: the number of cores; no output "
             "depends on it)")
      .flag("quiet", "no progress on stderr")
      .positional("scenario", "a scenario file");
  if (!cl.parse(args)) return 0;
  const std::string path = cl.arguments().front();
  fedrl::ParamSet params = fedrl::read_params(path);
  for (const std::string& o : cl.all("set")) params.apply_override(o);
  if (cl.has("seed"))  // after every --set, blamed on --seed
    params.apply_override(
        fmt::format("run.seed={}", cl.integer("seed", 0, std::numeric_limits<std::int64_t>::max())),
        fedrl::ParamOrigin{"--seed", 0});
  const bool quiet = cl.has("quiet");
  fedrl::Scenario s = fedrl::build_scenario(params);
  s.threads = jobs_option(cl);
  if (s.n_agents >= kLargeRunAgents && s.network.model != "simgrid") run_in_large_build(quiet);
  // The output directory is made ready (and found writable) before the run; a run that fails
  // leaves no directory it created.
  fedrl::OutputDir out(cl.has("out") ? cl.get("out") : "runs/" + fedrl::file_stem(path),
                       cl.has("out") ? "--out" : "the output directory");
  Progress progress(quiet);
  const fedrl::RunResult r = fedrl::run_scenario(
      s, quiet ? fedrl::ProgressFn{} : fedrl::ProgressFn([&](double f) { progress(f); }));
  fedrl::write_outputs(out.path(), s, r);
  out.keep();

  int n_adv = static_cast<int>(s.adversaries.size());
  fmt::print("fedrl run {} (seed {})\n", path, s.seed);
  fmt::print("  {:<20} {} ({} adversarial)\n", "agents", s.n_agents, n_adv);
  if (r.gradients)  // fedpg, fedpg_br: run.episodes counts each agent's gradient batches
    fmt::print("  {:<20} {} (a batch of episodes each)\n", "rounds per agent", s.episodes);
  else
    fmt::print("  {:<20} {}\n", "episodes per agent", s.episodes);
  if (r.worst_return) {  // the control tasks: returns
    fmt::print("  {:<20} {:.2f}\n", "eval return", r.eval_return);
    if (r.curve_trajectories_to_target)
      fmt::print("  {:<20} {:.0f} trajectories per agent (greedy curve >= {})\n", "target reached",
                 *r.curve_trajectories_to_target, s.target_return);
    if (r.gradients)
      fmt::print("  {:<20} {} (gradient staleness: mean {:.2f}, largest {})\n", "server steps",
                 r.server_steps, r.staleness_mean, r.staleness_max);
    if (r.baseline_eval_return)
      fmt::print("  {:<20} {:.2f}\n", "baseline return", *r.baseline_eval_return);
    if (r.trajectories_to_target)
      fmt::print("  {:<20} {:.0f} (training return >= {})\n", "trajectories to target",
                 *r.trajectories_to_target, s.target_return);
  } else if (!r.mean_safe_flight) {  // GridWorld: win ratios; AutoNav: the safe flight below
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
  // Parameters can outgrow the doubles (an attack at lambda = n - 1 does): no NaN is printed.
  if (std::isfinite(r.consensus_std))
    fmt::print("  {:<20} {:.4f}\n", "consensus std", r.consensus_std);
  else
    fmt::print("  {:<20} overflow (the parameters outgrew the doubles)\n", "consensus std");
  if (r.policy_disagreement)
    fmt::print("  {:<20} {:.4f} (mean TV distance, {} visited states)\n", "policy disagreement",
               *r.policy_disagreement, r.visited_states);
  if (r.consensus_overflow_round)
    fmt::print("  {:<20} consensus statistics not finite from round {} ({:.3f} s)\n", "overflow",
               *r.consensus_overflow_round, *r.consensus_overflow_seconds);
  if (!r.non_finite_agents.empty()) {
    std::string who;
    for (int i : r.non_finite_agents) who += (who.empty() ? "" : ", ") + std::to_string(i);
    fmt::print("  {:<20} non-finite values in the final parameters of agents {}\n", "overflow",
               who);
  }
  fmt::print("  {:<20} {:.3f} s\n", "simulated time", r.sim_time_seconds);
  if (r.mean_round_period_seconds)
    fmt::print("  {:<20} {:.4f} s\n", "mean round period", *r.mean_round_period_seconds);
  if (r.time_to_target_seconds)
    fmt::print("  {:<20} {:.3f} s (episode {})\n", "time to target WR", *r.time_to_target_seconds,
               *r.episode_at_target);
  if (r.retransmissions > 0 || r.lost > 0)
    fmt::print("  {:<20} {} retransmissions, {} lost\n", "network", r.retransmissions, r.lost);
  if (r.detection) {
    for (const auto& d : r.detection_adversaries) {
      const std::string share =
          d.decisions_attacking > 0
              ? fmt::format("; flagged by {} of {} decisions since its attack",
                            d.decisions_attacking_flagged, d.decisions_attacking)
              : std::string();
      if (!d.detected_seconds) {
        fmt::print("  {:<20} agent {} not flagged at the end ({}{})\n", "detection", d.agent,
                   r.detector, share);
        continue;
      }
      fmt::print("  {:<20} agent {} flagged for good at {:.3f} s, round {} ({}{})\n", "detection",
                 d.agent, *d.detected_seconds, *d.detected_round, r.detector, share);
      if (d.latency_seconds)
        fmt::print(
            "  {:<20} {:.3f} s, {:g} honest episodes ({} of its own), {} rounds after its first "
            "attacking update{}\n",
            "latency", *d.latency_seconds, d.latency_episodes.value_or(0.0),
            d.latency_adversary_episodes.value_or(0), *d.latency_rounds,
            d.flagged_before_attack ? " (negative: flagged before it)" : "");
      else
        fmt::print("  {:<20} it never sent an attacking update\n", "latency");
    }
    fmt::print("  {:<20} {:.4f} of honest agent-episodes, {} honest agents flagged at the end\n",
               "false alarms", r.false_alarm_rate.value_or(0.0), r.honest_flagged_at_end);
    if (r.false_alarm_rate_pretrain)
      fmt::print("  {:<20} {:.4f} of honest agent-episodes in pre-train ({} episodes)\n", "",
                 *r.false_alarm_rate_pretrain, r.pretrain_episodes);
  }
  fmt::print("  {:<20} {:.3f} s\n", "wall time", r.wall_seconds);
  fmt::print("  {:<20} {} events, {} messages, {} bytes\n", "counts", r.events, r.messages,
             r.bytes);
  fmt::print("  {:<20} {}\n", "fingerprint", r.fingerprint);
  fmt::print("  {:<20} {}/summary.json, {}/episodes.csv\n", "outputs", out.path(), out.path());
  return 0;
}

// --shard I/N: 0 <= I < N.
std::pair<int, int> shard_option(const CommandLine& cl) {
  constexpr std::int64_t kMaxShards = 1000000;
  const std::string& text = cl.get("shard");
  const auto slash = text.find('/');
  std::int64_t i = -1, n = 0;
  auto whole = [](const std::string& t, std::int64_t& v) {
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return !t.empty() && ec == std::errc() && end == t.data() + t.size();
  };
  if (slash == std::string::npos || !whole(text.substr(0, slash), i) ||
      !whole(text.substr(slash + 1), n) || n < 1 || n > kMaxShards || i < 0 || i >= n)
    throw UsageError("sweep", fedrl::input_message(
                                  "--shard", 0, "",
                                  fmt::format("I/N, integers with 0 <= I < N <= {}", kMaxShards),
                                  fmt::format("\"{}\"", text)));
  return {static_cast<int>(i), static_cast<int>(n)};
}

int cmd_sweep(const std::vector<std::string>& args) {
  CommandLine cl = command_line(kSweep);
  cl.value("jobs", "N", "a number", "worker threads (default: the number of cores)")
      .value("shard", "I/N", "I/N",
             "run only the runs whose index is I mod N, into the same DIR/runs/ layout, and write "
             "no table (one task of a sweep spread over machines that share DIR)")
      .flag("merge",
            "run nothing: write DIR/results.csv and aggregate.csv from the finished runs; exit 3, "
            "naming the runs not finished, if any is missing")
      .flag("list",
            "run nothing: print the runs (of --shard's, if given) as TSV: run, config, seed, state "
            "(done, missing, stale, bad), dir, label")
      .value("out", "DIR", "a directory", "output directory (default: runs/<sweep name>)")
      .flag("quiet", "no progress on stderr and no table")
      .positional("sweep file", "a sweep file");
  if (!cl.parse(args)) return 0;
  if (cl.has("merge") && cl.has("list"))
    throw UsageError("sweep", "--merge and --list exclude each other");
  if (cl.has("merge") && cl.has("shard"))
    throw UsageError("sweep", "--merge writes the whole sweep's tables: no --shard with it");
  const std::string path = cl.arguments().front();
  fedrl::SweepOptions opt;
  opt.jobs = jobs_option(cl);
  if (cl.has("shard")) std::tie(opt.shard, opt.shards) = shard_option(cl);
  if (cl.has("out")) opt.out = cl.get("out");
  opt.quiet = cl.has("quiet");
  const fedrl::SweepPlan plan = fedrl::load_sweep(path);
  if (opt.out.empty()) {
    opt.out = "runs/" + fedrl::file_stem(path);
    opt.out_option = "the output directory";
  }
  if (cl.has("list")) {
    fmt::print("{}", fedrl::sweep_list_tsv(plan, opt));
    return 0;
  }
  if (cl.has("merge")) return fedrl::merge_sweep(plan, opt);
  fedrl::run_sweep(plan, opt);
  return 0;
}

// Runs analysis/report.py with the system python (which has matplotlib and numpy) over run and
// sweep directories; its exit code is ours.
int cmd_report(const std::vector<std::string>& args) {
  CommandLine cl = command_line(kReport);
  cl.value("out", "REPORT_DIR", "a directory", "report directory (default: report)")
      .positional("directory", "run or sweep directories", true);
  if (!cl.parse(args)) return 0;
  const std::vector<std::string>& dirs = cl.arguments();
  const std::string out = cl.has("out") ? cl.get("out") : "report";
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
  else if (rc != 2)  // 2: bad input, which report.py has named in its one message
    fmt::print(stderr, "fedrl report: report.py failed (exit {})\n", rc);
  return rc;
}

int cmd_explain(const std::vector<std::string>& args) {
  CommandLine cl = command_line(kExplain);
  cl.flag("markdown", "the reference as Markdown (docs/reference.md)");
  if (!cl.parse(args)) return 0;
  fmt::print("{}", cl.has("markdown") ? fedrl::explain_params_markdown() : fedrl::explain_params());
  return 0;
}

int cmd_bench(const std::vector<std::string>& args) {
  CommandLine cl = command_line(kBench);
  cl.flag("quick", "a tenth of the work: quicker, noisier figures");
  if (!cl.parse(args)) return 0;
  return fedrl::run_bench(cl.has("quick"));
}

// fedrl itself: its usage lists the commands; its options are --help and --version.
CommandLine fedrl_options() {
  std::string about = "\ncommands:\n";
  for (const auto& c : kCommands) about += fmt::format("  {}\n      {}\n", c.synopsis, c.about);
  about += "'fedrl COMMAND --help' (or 'fedrl help COMMAND') lists a command's options.";
  CommandLine cl("", "fedrl COMMAND [ARGUMENTS]", about);
  cl.flag("version", "print the version");
  return cl;
}

int run_command(const std::string& cmd, const std::vector<std::string>& args) {
  if (cmd == "run") return cmd_run(args);
  if (cmd == "sweep") return cmd_sweep(args);
  if (cmd == "report") return cmd_report(args);
  if (cmd == "explain") return cmd_explain(args);
  if (cmd == "bench") return cmd_bench(args);
  // Started by fedrl itself for runs that need their own process (experiments/worker_client.hpp).
  if (cmd == "worker") return fedrl::worker_main();
  // Started by `fedrl bench` for each of its runs at scale (scenarios/bench.hpp).
  if (cmd == "bench-case") return fedrl::run_bench_case(args);
  if (cmd == "help") {  // fedrl help [COMMAND]
    if (args.empty()) return run_command("--help", {});
    if (args.size() > 1) throw UsageError("", fmt::format("unexpected argument '{}'", args[1]));
    if (args[0] == "help" || args[0][0] == '-')
      throw UsageError("", fmt::format("unknown command '{}'", args[0]));
    return run_command(args[0], {"--help"});
  }
  if (!cmd.empty() && cmd[0] == '-') {
    std::vector<std::string> all = {cmd};
    all.insert(all.end(), args.begin(), args.end());
    CommandLine cl = fedrl_options();
    if (cl.parse(all) && cl.has("version"))
      fmt::print("fedrl {} (fingerprint epoch {})\n", FEDRL_VERSION, fedrl::kFingerprintEpoch);
    return 0;
  }
  throw UsageError("", fmt::format("unknown command '{}'", cmd));
}

}  // namespace

int main(int argc, char** argv) {
#if FEDRL_MIMALLOC
  // 2 MiB pages (transparent huge pages, where the kernel grants them) for what mimalloc maps from
  // now on, unless MIMALLOC_LARGE_OS_PAGES in the environment says otherwise (mimalloc has read
  // its options before main, so a default set here would come too late).
  if (std::getenv("MIMALLOC_LARGE_OS_PAGES") == nullptr)
    mi_option_set_enabled(mi_option_large_os_pages, true);
#endif
  g_argv.assign(argv, argv + argc);
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    fedrl_options().print_help(std::cerr);
    return 2;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  try {
    return run_command(cmd, args);
  } catch (const UsageError& e) {
    fmt::print(stderr, "fedrl: {}\n{}\n", e.what(), fedrl::usage_hint(e.command()));
    return 2;
  } catch (const fedrl::InputError& e) {
    fmt::print(stderr, "fedrl: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "fedrl: error: {}\n", e.what());
    return 1;
  }
}
