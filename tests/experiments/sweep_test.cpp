// The merge of a sweep as a unit: the tables merge_sweep writes from the runs' row.csv files are
// those run_sweep wrote, every run counted (the last one too), and a row changed after its run is
// refused naming its file, line, column and value, where a rerun runs it again.
#include "experiments/sweep.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "experiments/sweep_tables.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// 2 attacks x 2 seeds of the small golden scenario, 4 episodes each: 4 runs in well under 1 s.
struct SmallSweep {
  test::TempDir dir;
  SweepPlan plan;
  SweepOptions opt;
  SmallSweep() {
    const std::string file = dir.file(
        "sweep.toml", "scenario = \"" + std::string(FEDRL_TEST_DATA_DIR) +
                          "/golden/small.toml\"\nseeds = [1, 2]\n[set]\n\"run.episodes\" = 4\n"
                          "\"run.eval_episodes\" = 2\n[grid]\n"
                          "\"adversary.attack\" = [\"adaming\", \"random\"]\n");
    plan = load_sweep(file);
    opt.jobs = 2;
    opt.quiet = true;
    opt.out = (dir.path / "out").string();
  }
  std::string row(std::size_t i) const {
    return run_dir(opt.out, static_cast<int>(i / 2), plan.seeds[i % 2]) + "/row.csv";
  }
  std::string results() const { return slurp(opt.out + "/results.csv"); }
  // Replaces `from` by `to` in run i's row.csv (the first time it occurs after its header).
  void edit(std::size_t i, const std::string& from, const std::string& to) const {
    std::string t = slurp(row(i));
    const auto at = t.find(from, t.find('\n'));
    REQUIRE(at != std::string::npos);
    t.replace(at, from.size(), to);
    std::ofstream(row(i)) << t;
  }
};
}  // namespace

TEST_CASE("merge: the tables of the runs, byte for byte those of the sweep, every run counted") {
  SmallSweep w;
  REQUIRE(w.plan.size() == 4);
  CHECK(run_sweep(w.plan, w.opt) == 4);
  const std::string results = w.results(), aggregate = slurp(w.opt.out + "/aggregate.csv");
  int lines = 0;
  for (char c : results) lines += c == '\n';
  CHECK(lines == 5);  // the header and the 4 runs
  std::filesystem::remove(w.opt.out + "/results.csv");
  std::filesystem::remove(w.opt.out + "/aggregate.csv");
  CHECK(merge_sweep(w.plan, w.opt) == 0);
  CHECK(w.results() == results);
  CHECK(slurp(w.opt.out + "/aggregate.csv") == aggregate);
  // Without the last run's row the merge writes nothing and says which run is missing.
  const std::string last = slurp(w.row(3));
  std::filesystem::remove(w.row(3));
  std::filesystem::remove(w.opt.out + "/results.csv");
  CHECK(merge_sweep(w.plan, w.opt) == kSweepIncomplete);
  CHECK_FALSE(std::filesystem::exists(w.opt.out + "/results.csv"));
  Headers h;
  Row r;
  CHECK(run_state(w.plan, 3, w.opt.out, h, r) == RunState::missing);
  CHECK(run_state(w.plan, 0, w.opt.out, h, r) == RunState::done);
  // A rerun runs that run alone.
  CHECK(run_sweep(w.plan, w.opt) == 1);
  CHECK(slurp(w.row(3)) == last);
  CHECK(w.results() == results);
}

TEST_CASE(
    "merge: a row changed after its run is refused (file, line, column, value); a rerun mends it") {
  SmallSweep w;
  run_sweep(w.plan, w.opt);
  const std::string results = w.results();
  // A cell that is not a number where aggregate.csv averages numbers.
  const std::string good = slurp(w.row(1));
  const std::string header = good.substr(0, good.find('\n'));
  const auto col = header.find("win_ratio");
  REQUIRE(col == 0);  // win_ratio is row.csv's first column
  const std::string value =
      good.substr(header.size() + 1, good.find(',', header.size()) - header.size() - 1);
  w.edit(1, value + ",", "x1\r,");
  std::string msg = test::input_error_of([&] { merge_sweep(w.plan, w.opt); });
  CHECK(msg.find(w.row(1) +
                 ":2:1: win_ratio: expected a number, null or nothing, found \"x1\\x0d\"") == 0);
  // A plausible wrong value: a number, but not the one its run wrote (row_digest).
  std::ofstream(w.row(1)) << good;
  w.edit(1, value + ",", "0.5,");
  if (value == "0.5") w.edit(1, "0.5,", "0.25,");
  msg = test::input_error_of([&] { merge_sweep(w.plan, w.opt); });
  CHECK(msg.find(w.row(1) + ":2:") == 0);
  CHECK(msg.find("row_digest: expected the digest of the row's other cells") != std::string::npos);
  // A dropped column: the column does not vanish from results.csv; the row is refused.
  std::string t = good;
  const auto comma = t.find(',');
  t.erase(0, comma + 1);
  const auto nl = t.find('\n');
  t.erase(nl + 1, t.find(',', nl) - nl);
  std::ofstream(w.row(1)) << t;
  msg = test::input_error_of([&] { merge_sweep(w.plan, w.opt); });
  CHECK(msg.find(w.row(1) + ":2:") == 0);
  CHECK(w.results() == results);  // nothing written
  Headers h;
  Row r;
  CHECK(run_state(w.plan, 1, w.opt.out, h, r) == RunState::bad);
  // The sweep runs it again, and the merge then gives the sweep's tables.
  CHECK(run_sweep(w.plan, w.opt) == 1);
  CHECK(slurp(w.row(1)) == good);
  CHECK(merge_sweep(w.plan, w.opt) == 0);
  CHECK(w.results() == results);
}

TEST_CASE("config_hash covers the contents of the files a configuration names, not their paths") {
  test::TempDir dir;
  const std::string trace = dir.file("avail.csv", "client_id,offline_from_s,offline_to_s\na,1,2\n");
  dir.file("b.csv", "client_id,offline_from_s,offline_to_s\nb,1,2\n");
  ParamSet p = params_from_string(
      "[federation]\nn_agents = 2\n[network]\nmodel = \"analytic\"\navailability_trace = \"" +
          trace + "\"\n",
      (dir.path / "s.toml").string());
  const std::string before = config_hash(p);
  CHECK(config_hash(p) == before);
  // An edit of the trace (same path) is another configuration.
  std::ofstream(trace) << "client_id,offline_from_s,offline_to_s\na,1,3\n";
  std::filesystem::last_write_time(
      trace, std::filesystem::last_write_time(trace) + std::chrono::seconds(1));
  CHECK(config_hash(p) != before);
  // So is an edit of a maze (the task's data file).
  const std::string maze = dir.file(
      "m.txt", slurp(std::string(FEDRL_TEST_DATA_DIR) + "/../../envs/gridworld/mazes/maze00.txt"));
  p.set("env.mazes", std::vector<std::string>{maze});
  const std::string with_maze = config_hash(p);
  std::ofstream(maze, std::ios::app) << "\n";
  std::filesystem::last_write_time(
      maze, std::filesystem::last_write_time(maze) + std::chrono::seconds(1));
  CHECK(config_hash(p) != with_maze);
  // Every key that names a file is covered (a new one must be added to input_files).
  std::vector<std::string> keys;
  for (const auto& [k, path] : input_files(p)) keys.push_back(k);
  CHECK(std::find(keys.begin(), keys.end(), "network.availability_trace") != keys.end());
  CHECK(std::find(keys.begin(), keys.end(), "env.mazes") != keys.end());
  // (A key naming a file says it is a path "relative to the scenario".)
  for (const ParamSpec& s : param_specs()) {
    if (s.doc.find("relative to the scenario") == std::string::npos) continue;
    INFO(s.key << ": " << s.doc);
    static const std::vector<std::string> covered = {
        "timing.device_trace", "network.availability_trace", "network.platform", "env.mazes",
        "autonav.floorplans"};
    CHECK(std::find(covered.begin(), covered.end(), s.key) != covered.end());
  }
}
