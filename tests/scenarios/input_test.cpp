// Bad input is refused before a run, with its real range: integers that a C++ int holds,
// durations that the nanosecond clock holds, distributions whose every draw is usable, files that
// are regular files, output directories that can be written, sweeps whose every run is what it
// says. And what cannot be known before a run (the clock overflowing as it goes) stops it with
// an InputError, never an abort.
#include <doctest/doctest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "engine/files.hpp"
#include "engine/rng.hpp"
#include "engine/time.hpp"
#include "experiments/runner.hpp"
#include "experiments/sweep.hpp"
#include "network/link_params.hpp"
#include "test_util.hpp"

using namespace fedrl;
using test::load_error;

namespace {
namespace fs = std::filesystem;

using test::TempDir;

constexpr const char* kSmall =
    "[federation]\nn_agents = 2\n[run]\nepisodes = 3\neval_episodes = 1\n";
}  // namespace

TEST_CASE("every int key has the range of the int that holds it; the seeds are 64-bit") {
  for (const ParamSpec& s : param_specs()) {
    if (s.type != ParamType::kInt && s.type != ParamType::kIntList) continue;
    INFO(s.key);
    if (s.key == "run.seed" || s.key == "autonav.init_seed" || s.key == "policy.init_seed") {
      CHECK_FALSE(s.max);
    } else {
      REQUIRE(s.max);
      CHECK(*s.max <= 2147483647.0);
    }
  }
  CHECK(load_error("[run]\nepisodes = 2147483648\n") ==
        "test.toml:2: run.episodes: expected an integer in [1, 2147483647], found 2147483648 (an "
        "integer)");
  CHECK(load_error("[coma]\nlow_comm = 4294967296\n")
            .find("coma.low_comm: expected an integer "
                  "in [1, 2147483647]") != std::string::npos);
  CHECK(load_error("[adversary]\nagents = [0]\nstart_episode = [4294967297]\n")
            .find("adversary.start_episode: expected an integer or an array of integers in [1, "
                  "2147483647], found 4294967297") != std::string::npos);
  // The limit itself is a valid value, and a seed may use all 63 bits.
  const Scenario s =
      test::scenario_from(kSmall, {"coma.high_comm=2147483647", "run.seed=9223372036854775807"});
  CHECK(s.federation.coma().high_comm == 2147483647);
  CHECK(s.seed == 9223372036854775807ull);
}

TEST_CASE("every duration key is within the clock's range; a positive one is at least 1 ns") {
  int durations = 0;
  for (const ParamSpec& s : param_specs()) {
    if (s.unit != "s" || (s.type != ParamType::kDouble && s.type != ParamType::kDoubleList))
      continue;
    INFO(s.key);
    ++durations;
    REQUIRE(s.max);
    CHECK(*s.max <= kClockMaxSeconds);
    REQUIRE(s.min);
    CHECK_FALSE(s.min_exclusive);
    CHECK((*s.min == 0.0 || *s.min == kClockMinPositiveSeconds));
  }
  CHECK(durations >= 8);
  CHECK(load_error("[timing]\nupdate_time = 1e300\n") ==
        "test.toml:2: timing.update_time: expected a number or an array of numbers in [0, "
        "9223372036], found 1e+300 (a number)");
  // 1e-10 s is 0 on the clock: a timeout that must be > 0 cannot be that.
  CHECK(load_error("[network]\nretransmit_timeout = 1e-10\n") ==
        "test.toml:2: network.retransmit_timeout: expected a finite number in [5e-10, "
        "9223372036], found 1e-10 (a number)");
  CHECK(load_error(kSmall, {"federation.reply_timeout=9223372036"}).empty());
  CHECK(load_error(kSmall, {"federation.reply_timeout=9223372037"}) ==
        "--set: federation.reply_timeout: expected a finite number in [0, 9223372036], found "
        "9223372037 (an integer)");
}

TEST_CASE("durations that add up in one piece must fit the clock too") {
  // 100 steps of 1e9 s: each fits, the episode does not.
  CHECK(load_error(kSmall, {"timing.step_time=1e9"}) ==
        "--set: timing.step_time: expected an episode (env.max_steps x timing.step_time + "
        "timing.update_time) within the clock's range (9223372036 s), found 100 x 1000000000 s + "
        "0.002 s for agent 0");
  CHECK(load_error(kSmall, {"timing.step_time=9e7"}).empty());  // 9e9 s an episode
  CHECK(load_error(kSmall, {"timing.step_time=9e7", "env.max_steps=103"})
            .find("--set: timing.step_time: expected an episode") == 0);
}

TEST_CASE("the draws of a distribution lie within its exact bounds") {
  const double z = Rng::normal_max();  // 8.571674348652905
  struct Row {
    const char* text;
    double lo, hi;
  };
  const Row rows[] = {
      {"0.25", 0.25, 0.25},
      {"uniform(1,2)", 1.0, 2.0},
      {"normal(10,1)", 1.4283256513470945, 18.571674348652905},
      {"normal(1,1)", 0.0, 1.0 + z},  // clamped at 0
      {"lognormal(0,1)", std::exp(-z), std::exp(z)},
      {"lognormal(-1000,0)", 0.0, 0.0},  // exp(-1000) is 0 in doubles
      {"exp(2)", 0.0, 73.4736011393542},
  };
  for (const Row& r : rows) {
    INFO(r.text);
    const Dist d = *parse_dist(r.text);
    CHECK(d.min_value() == doctest::Approx(r.lo).epsilon(1e-14));
    CHECK(d.max_value() == doctest::Approx(r.hi).epsilon(1e-14));
    Rng rng(3);
    for (int i = 0; i < 20000; ++i) {
      const double x = d.draw(rng);
      CHECK(x >= d.min_value());
      CHECK(x <= d.max_value());
    }
  }
}

TEST_CASE("a link distribution is refused where one of its draws would be unusable") {
  const std::string analytic = std::string(kSmall) + "[network]\nmodel = \"analytic\"\n";
  CHECK(load_error(analytic, {"network.latency=\"exp(1e300)\""})
            .find("found \"exp(1e300)\" (it can draw 3.67e+301 s)") != std::string::npos);
  CHECK(load_error(analytic, {"network.latency=\"normal(5e9,1e9)\""}).find("(it can draw") !=
        std::string::npos);
  CHECK(load_error(analytic, {"network.latency=\"uniform(0,9e9)\""}).empty());
  // Bandwidth: every draw finite and > 0.
  CHECK(load_error(analytic, {"network.bandwidth=\"lognormal(-1000,0)\""})
            .find("found \"lognormal(-1000,0)\" (it can draw 0)") != std::string::npos);
  CHECK(load_error(analytic, {"network.bandwidth=\"exp(1e7)\""}).find("(it can draw 0)") !=
        std::string::npos);
  CHECK(
      load_error(analytic, {"network.bandwidth=\"lognormal(1000,0)\""}).find("(it can draw inf)") !=
      std::string::npos);
  CHECK(load_error(analytic, {"network.bandwidth=\"normal(1e7,1e7)\""}).find("(it can draw 0)") !=
        std::string::npos);
  CHECK(load_error(analytic, {"network.bandwidth=\"normal(1e7,1e5)\""}).empty());
  CHECK(load_error(analytic, {"network.bandwidth=\"lognormal(14,0.3)\""}).empty());
  // 1e-300 bytes/s is > 0, but the largest message (81 x 4 values of 4 bytes + 64) would take
  // 1.36e303 s.
  CHECK(load_error(analytic, {"network.bandwidth=\"1e-300\""}) ==
        "--set: network.bandwidth: expected links on which the largest message (1360 bytes) "
        "crosses within the clock's range (9223372036 s: latency + jitter + bytes / bandwidth, at "
        "the slowest draw), found [\"1e-300\"] (1.36e+303 s on agent 0's links)");
  // 1360 bytes in 9e9 s: 1.5e-7 bytes/s still fits.
  CHECK(load_error(analytic, {"network.bandwidth=\"1.6e-7\""}).empty());
  CHECK(load_error(analytic, {"network.bandwidth=\"1.4e-7\""}).find("network.bandwidth") == 7);
}

TEST_CASE("keys a network model would ignore are refused under it") {
  CHECK(load_error(kSmall, {"network.loss=0.1"}) ==
        "--set: network.loss: expected 0 with network.model = \"ideal\" (it loses nothing: "
        "losses need \"analytic\" or \"simgrid\"), found 0.1");
  CHECK(load_error(kSmall, {"network.outages=\"agent:1@0-5\""})
            .find("--set: network.outages: expected no windows with network.model = \"ideal\"") ==
        0);
  CHECK(load_error(kSmall, {"network.model=\"simgrid\"", "network.jitter=0.01"})
            .find("network.jitter: expected 0 with network.model = \"simgrid\"") !=
        std::string::npos);
  CHECK(load_error(kSmall, {"network.model=\"analytic\"", "network.loss=0.1", "network.jitter=0.01",
                            "network.outages=\"agent:1@0-5\""})
            .empty());
  // An outage window must end within the clock.
  CHECK(load_error(kSmall, {"network.model=\"analytic\"", "network.outages=\"agent:1@0-1e10\""})
            .find("with 0 <= A < B <= 9223372036 seconds") != std::string::npos);
}

TEST_CASE("--set takes one value: a line break cannot slip a second assignment in") {
  CHECK(load_error(kSmall, {"run.episodes=3\nrun.seed=2"}) ==
        "--set: run.episodes: expected one value (TOML syntax, or a bare word), found "
        "\"3\\nrun.seed=2\" (more than one value)");
  CHECK(load_error(kSmall, {"run.name=a\nb"}) ==
        "--set: run.name: expected one value (TOML syntax, or a bare word on one line), found "
        "\"a\\nb\" (a line break in the value)");
  // A TOML string may hold a line break; it reads back through the outputs' TOML text.
  const Scenario s = test::scenario_from(kSmall, {"run.name=\"a\\nb\""});
  CHECK(s.name == "a\nb");
  CHECK(to_toml(s.params.value("run.name")) == "\"a\\nb\"");
}

TEST_CASE("a message names where the value came from: a sweep's line, --seed, or the file") {
  ParamSet p = params_from_string(kSmall, "scenario.toml");
  CHECK(test::input_error_of([&] {
          p.apply_override("run.episodes=0", ParamOrigin{"sweep.toml", 7});
        }) ==
        "sweep.toml:7: run.episodes: expected an integer in [1, 2147483647], found 0 (an "
        "integer)");
  p.apply_override("run.seed=5", ParamOrigin{"--seed", 0});
  CHECK(p.origin("run.seed").file == "--seed");
  // A key at its default is blamed on the file that left it so, not on "default".
  CHECK(test::input_error_of([&] { p.fail("federation.reply_timeout", "E", "0"); }) ==
        "scenario.toml: federation.reply_timeout: expected E, found 0 (the default)");
  // A check across keys blames the one the user set.
  CHECK(load_error("[federation]\nrounds = \"async\"\n[network]\nmodel = \"analytic\"\n"
                   "transport = \"lossy\"\n")
            .find("test.toml:5: network.transport: expected \"reliable\" unless "
                  "federation.reply_timeout > 0") == 0);
}

TEST_CASE("input files must be readable regular files; a FIFO is refused without blocking") {
  TempDir d;
  const std::string good = d.file("good.toml", "[run]\nepisodes = 3\n");
  CHECK(read_input_file(good, "a scenario file") == "[run]\nepisodes = 3\n");
  auto error = [](const std::string& path) {
    return test::input_error_of([&] { read_input_file(path, "a scenario file"); });
  };
  CHECK(error(d.path.string()) == d.path.string() +
                                      ": expected a scenario file (a readable regular file), "
                                      "found a directory");
  const std::string fifo = (d.path / "fifo").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK(error(fifo).find("found a FIFO") != std::string::npos);
  CHECK(error("/dev/null").find("found a character device") != std::string::npos);
  CHECK(error((d.path / "none.toml").string()).find("found nothing (no such file or directory)") !=
        std::string::npos);
  // The scenario loader goes through it.
  CHECK(test::input_error_of([&] { read_params(fifo); }).find("found a FIFO") != std::string::npos);
}

TEST_CASE("an output directory is made and probed before a run, and removed if unused") {
  TempDir d;
  const std::string nested = (d.path / "a" / "b").string();
  {
    OutputDir out(nested, "--out");
    CHECK(fs::is_directory(nested));
  }
  CHECK_FALSE(fs::exists(d.path / "a"));  // a run that failed leaves nothing it created
  {
    OutputDir out(nested, "--out");
    out.keep();
  }
  CHECK(fs::is_directory(nested));
  const std::string file = d.file("f", "x");
  auto error = [](const std::string& path) {
    return test::input_error_of([&] { OutputDir out(path, "--out"); });
  };
  CHECK(error(file) ==
        "--out: expected a directory fedrl can write, found \"" + file + "\" (a file)");
  CHECK(error(file + "/x") == "--out: expected a directory fedrl can write, found \"" + file +
                                  "/x\" (\"" + file + "\" is a file)");
  CHECK(error("/proc/fedrl-test").find("(cannot be created: ") != std::string::npos);
  // A directory that exists but takes no file (what a read-only file system does, even for root).
  CHECK(error("/proc/self")
            .find("--out: expected a directory fedrl can write, found "
                  "\"/proc/self\" (no file can be created in it: ") == 0);
  CHECK_FALSE(fs::exists("/proc/fedrl-test"));
}

TEST_CASE("sweeps: seeds are the sweep's own, values are values, runs are expanded lazily") {
  TempDir d;
  const std::string scenario = d.file("s.toml", kSmall);
  auto sweep_error = [&](const std::string& text) {
    const std::string path = d.file("sweep.toml", "scenario = \"s.toml\"\n" + text);
    return test::input_error_of([&] { load_sweep(path); });
  };
  const std::string where = (d.path / "sweep.toml").string();
  CHECK(sweep_error("[grid]\n\"run.seed\" = [1, 2]\n") ==
        where +
            ":3: run.seed: expected the seeds in the sweep's `seeds` key (a count or a "
            "list), found run.seed in [grid]");
  CHECK(sweep_error("[set]\n\"run.seed\" = 4\n").find("found run.seed in [set]") !=
        std::string::npos);
  CHECK(sweep_error("[[case]]\n\"run.seed\" = 4\n").find("found run.seed in [[case]]") !=
        std::string::npos);
  CHECK(sweep_error("seeds = [3, 1, 3]\n") ==
        where + ":2: seeds: expected distinct seeds (each is one run), found 3 twice");
  CHECK(sweep_error("[grid]\n\"run.name\" = [\"a\", {x = 1}]\n") ==
        where + ":3: run.name: expected a string, found a table");
  CHECK(sweep_error("[set]\n\"run.name\" = 1979-05-27T07:32:00Z\n") ==
        where + ":3: run.name: expected a string, found a date or time");
  // A value valid alone but not in its configuration is blamed on its line before any run.
  CHECK(sweep_error("[[case]]\n\"network.model\" = \"analytic\"\n\"network.transport\" = "
                    "\"lossy\"\n") ==
        where +
            ":4: network.transport: expected \"reliable\" with federation.rounds = \"sync\", "
            "found \"lossy\"");
  const std::string dot = d.file("dot.toml", "scenario = \".\"\n");
  CHECK(test::input_error_of([&] { load_sweep(dot); }) ==
        dot + ":1: scenario: " + (d.path / ".").string() +
            ": expected a scenario file (a readable regular file), found a directory");

  // 200000 seeds x 2 configurations: the plan holds the pieces, each run is made on demand in
  // the order of the expansion (configuration-major, seeds fastest).
  const std::string big = d.file(
      "big.toml", "scenario = \"s.toml\"\nseeds = 200000\n[grid]\n\"learner.lr\" = [0.1, 0.2]\n");
  const SweepPlan plan = load_sweep(big);
  CHECK(plan.size() == 400000);
  CHECK(plan.configs == 2);
  const SweepRun last = plan.run(399999);
  CHECK(last.config == 1);
  CHECK(last.seed == 200000);
  CHECK(last.label == "lr=0.2");
  CHECK(last.overrides == std::vector<std::string>{"learner.lr=0.2", "run.seed=200000"});
  const ParamSet p = plan.params(200000);
  CHECK(p.get_double("learner.lr") == 0.2);
  CHECK(p.get_int("run.seed") == 1);
  CHECK(p.origin("learner.lr").line == 4);
}

TEST_CASE("a run that would leave the clock's range stops with an InputError naming its keys") {
  // 9e7 s steps: an episode (at most 100 steps, 9e9 s) fits the clock, 1000 episodes of at least
  // one step each do not.
  const Scenario s = test::scenario_from(kSmall, {"timing.step_time=9e7", "run.episodes=1000"});
  const std::string e = test::input_error_of([&] { run_once(s); });
  CHECK(e.find("--set: timing.step_time: expected durations whose run fits the clock's range "
               "(9223372036 s, about 292 years), found timing.step_time = [90000000.0]: the run "
               "passes it after") == 0);
  CHECK(e.find("; also set: run.episodes = 1000") != std::string::npos);
}

TEST_CASE("federation.alpha_min = 1 with a tiny alpha_t trains locally, with finite parameters") {
  // k / 1e-310 overflowed and (1 - 1) * inf made every alpha, and then every parameter, NaN.
  const RunResult r = run_once(
      test::scenario_from(kSmall, {"federation.alpha_min=1", "federation.alpha_t=1e-310"}));
  CHECK(std::isfinite(r.consensus_std));
  CHECK(std::isfinite(r.consensus_norm));
  for (const RoundRecord& round : r.rounds) CHECK(round.alpha == 1.0);
}

TEST_CASE("progress is reported per episode, not per slice of simulated time") {
  // Agent 1 is offline for 1e6 s: the old 100 ms slices called progress 1e7 times.
  const Scenario s = test::scenario_from(
      kSmall, {"network.model=\"analytic\"", "network.outages=\"agent:1@0-1e6\""});
  long calls = 0;
  double last = 0;
  const RunResult r = run_once(s, [&](double f) {
    ++calls;
    last = f;
  });
  CHECK(r.sim_time_seconds > 1e6);
  CHECK(calls == 2 * 3);  // once per episode begun
  CHECK(last == 1.0);
}
