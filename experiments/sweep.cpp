#include "experiments/sweep.hpp"

#include <fmt/core.h>
#include <fmt/ostream.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <future>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "engine/files.hpp"
#include "engine/input_error.hpp"
#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
#include "experiments/sweep_tables.hpp"
#include "experiments/worker_client.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

namespace {
// Caches honest-twin results shared by the runs of a sweep (keyed by the twin's configuration).
// It keeps what apply_baseline and the wall time need, not the twin's per-episode records.
class TwinCache {
 public:
  RunResult get(const Scenario& twin) {
    const std::string key = config_hash(twin.params);
    std::shared_future<RunResult> fut;
    std::promise<RunResult> mine;
    bool compute = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      auto it = cache_.find(key);
      if (it == cache_.end()) {
        fut = mine.get_future().share();
        cache_.emplace(key, fut);
        compute = true;
      } else {
        fut = it->second;
      }
    }
    if (compute) {
      try {
        RunResult full = run_once(twin);
        RunResult slim;
        slim.win_ratio = full.win_ratio;
        slim.eval_return = full.eval_return;
        slim.mean_safe_flight = full.mean_safe_flight;
        slim.wall_seconds = full.wall_seconds;
        mine.set_value(std::move(slim));
      } catch (...) {
        mine.set_exception(std::current_exception());
      }
    }
    return fut.get();
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::shared_future<RunResult>> cache_;
};

// The assignments of configuration `config`: [set], its case's, then its grid values.
}  // namespace

bool in_selection(std::size_t index, const SweepOptions& opt) {
  return opt.shards <= 0 ||
         static_cast<int>(index % static_cast<std::size_t>(opt.shards)) == opt.shard;
}

void sweep_run_to_dir(const std::string& scenario, const std::vector<std::string>& overrides,
                      const std::string& dir) {
  const Scenario s = load_scenario(scenario, overrides);
  write_run(dir, s, run_scenario(s));
}

int run_sweep(const SweepPlan& plan, const SweepOptions& opt) {
  using Clock = std::chrono::steady_clock;
  check_sweep_memory(plan, opt.jobs);
  // Created (and found writable) only now that the whole sweep is valid; removed again if the
  // sweep fails before writing anything into it.
  const OutputDir out_dir(opt.out, opt.out_option);
  const std::string& out = out_dir.path();
  const std::size_t n = plan.size();
  std::vector<Row> rows(n);
  Headers headers;
  // Reuse finished runs with an unchanged configuration (hashed only where a row.csv exists).
  const bool sharded = opt.shards > 0;
  std::vector<std::size_t> todo;
  std::size_t selected = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_selection(i, opt)) continue;
    ++selected;
    const std::string row =
        run_dir(out, static_cast<int>(i / plan.seeds.size()), plan.seeds[i % plan.seeds.size()]) +
        "/row.csv";
    std::string why;
    const RunState st = std::filesystem::exists(row)
                            ? read_row(row, config_hash(plan.params(i)), headers, rows[i], &why)
                            : RunState::missing;
    if (st == RunState::bad && !opt.quiet)
      fmt::print(stderr, "fedrl sweep: {}; the run is run again\n", why);
    if (st != RunState::done) todo.push_back(i);
  }
  if (!opt.quiet && sharded)
    fmt::print(stderr, "fedrl sweep: shard {}/{}: {} of {} runs, {} to run, {} reused, {} jobs\n",
               opt.shard, opt.shards, selected, n, todo.size(), selected - todo.size(), opt.jobs);
  else if (!opt.quiet)
    fmt::print(stderr, "fedrl sweep: {} runs ({} configurations), {} to run, {} reused, {} jobs\n",
               n, plan.configs, todo.size(), n - todo.size(), opt.jobs);
  std::mutex mu;
  if (!sharded && todo.size() < n) write_tables(plan, rows, out);
  // The tables are rewritten as runs finish, at most about once a second (and never taking more
  // than a tenth of the time), and at the end.
  auto last_write = Clock::now();
  double write_cost = 0.0;
  TwinCache twins;
  std::atomic<std::size_t> next{0};
  std::size_t finished = 0;
  const auto t0 = Clock::now();
  std::exception_ptr failure;
  auto worker = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (failure) return;
      }
      const std::size_t i = todo[k];
      try {
        const SweepRun run = plan.run(i);
        const Scenario s = build_scenario(plan.params(i));
        const std::string dir = run_dir(out, run.config, run.seed);
        Metrics m;
        Row worker_row;
        if (needs_own_process(s)) {
          run_sweep_run_in_worker(plan.scenario, run.overrides, dir);
          std::lock_guard<std::mutex> lock(mu);  // headers is shared
          std::string why;
          if (read_row(dir + "/row.csv", config_hash(s.params), headers, worker_row, &why) !=
              RunState::done)
            throw std::runtime_error(dir + "/row.csv: the worker process left no row for this run" +
                                     (why.empty() ? "" : " (" + why + ")"));
        } else {
          const RunResult r =
              run_scenario(s, {}, [&](const Scenario& twin) { return twins.get(twin); });
          m = write_run(dir, s, r);
        }
        std::lock_guard<std::mutex> lock(mu);
        rows[i] = worker_row.done() ? worker_row : headers.row(m);
        ++finished;
        const auto now = Clock::now();
        if (!sharded && std::chrono::duration<double>(now - last_write).count() >=
                            std::max(1.0, 10 * write_cost)) {
          write_tables(plan, rows, out);
          last_write = Clock::now();
          write_cost = std::chrono::duration<double>(last_write - now).count();
        }
        if (!opt.quiet) {
          const double el = std::chrono::duration<double>(Clock::now() - t0).count();
          const double left = el / finished * (todo.size() - finished);
          fmt::print(
              stderr,
              "fedrl sweep: [{}/{}] {} seed {} done; {:.0f} s elapsed, about {:.0f} s left\n",
              finished, todo.size(), run.label, run.seed, el, left);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!failure) failure = std::current_exception();
        return;
      }
    }
  };
  std::vector<std::thread> threads;
  const int jobs = std::max(1, std::min<int>(opt.jobs, static_cast<int>(todo.size())));
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  // Every finished run, even on a failure (a shard writes no table).
  if (!sharded && finished > 0) write_tables(plan, rows, out);
  if (failure) std::rethrow_exception(failure);

  if (opt.quiet) return static_cast<int>(todo.size());
  if (sharded)
    fmt::print(
        "fedrl sweep {}: shard {}/{}: {} of {} runs in {}/runs ({} run now, {} reused); "
        "once every shard is done, --merge writes the tables\n",
        plan.file, opt.shard, opt.shards, selected, n, out, todo.size(), selected - todo.size());
  else
    print_table(plan, rows, out);
  return static_cast<int>(todo.size());
}

int merge_sweep(const SweepPlan& plan, const SweepOptions& opt) {
  const std::size_t n = plan.size();
  std::vector<Row> rows(n);
  Headers headers;
  std::vector<std::string> missing;
  std::size_t not_done = 0;
  constexpr std::size_t kShown = 20;
  for (std::size_t i = 0; i < n; ++i) {
    std::string why;
    const RunState st = run_state(plan, i, opt.out, headers, rows[i], &why);
    // A row changed after its run cannot be merged, nor silently taken for a missing run.
    if (st == RunState::bad) throw InputError(why + " (run the sweep again: it reruns this run)");
    if (st == RunState::done) continue;
    if (++not_done > kShown) continue;
    const SweepRun r = plan.run(i);
    missing.push_back(fmt::format(
        "  run {} (c{:03} seed {}, {}): {}", r.index, r.config, r.seed, r.label,
        st == RunState::missing
            ? "no row.csv"
            : "its row.csv is of another configuration (the sweep or a file it names changed)"));
  }
  if (not_done > 0) {
    fmt::print(stderr, "fedrl sweep: {}: {} of {} runs are not finished, no table written:\n",
               opt.out, not_done, n);
    for (const auto& line : missing) fmt::print(stderr, "{}\n", line);
    if (not_done > kShown) fmt::print(stderr, "  and {} more\n", not_done - kShown);
    fmt::print(stderr,
               "Run them (the shard I/N that holds run R has I = R mod N, or the whole sweep "
               "without --shard), then merge again; --list shows each run's state.\n");
    return kSweepIncomplete;
  }
  write_tables(plan, rows, opt.out);
  if (!opt.quiet) print_table(plan, rows, opt.out);
  return 0;
}

std::string sweep_list_tsv(const SweepPlan& plan, const SweepOptions& opt) {
  // A label is one TSV field: no tab or line break in it.
  auto field = [](std::string v) {
    std::replace_if(
        v.begin(), v.end(), [](char c) { return c == '\t' || c == '\n' || c == '\r'; }, ' ');
    return v;
  };
  std::string o = "run\tconfig\tseed\tstate\tdir\tlabel\n";
  Headers headers;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    if (!in_selection(i, opt)) continue;
    Row row;
    const RunState st = run_state(plan, i, opt.out, headers, row);
    const SweepRun r = plan.run(i);
    fmt::format_to(std::back_inserter(o), "{}\t{}\t{}\t{}\t{}\t{}\n", r.index, r.config, r.seed,
                   state_name(st), run_subdir(r.config, r.seed), field(r.label));
  }
  return o;
}

}  // namespace fedrl
