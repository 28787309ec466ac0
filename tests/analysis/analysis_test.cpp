#include <doctest/doctest.h>
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <thread>

#include "analysis/json.hpp"
#include "analysis/metrics.hpp"
#include "engine/files.hpp"
#include "engine/rng.hpp"
#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
}  // namespace

TEST_CASE("csv_number: the shortest decimal that reads back, null when not finite") {
  CHECK(csv_number(0.1) == "0.1");
  CHECK(csv_number(1.0) == "1");
  CHECK(csv_number(0.0005) == "0.0005");
  CHECK(csv_number(1.0 / 3.0) == "0.3333333333333333");
  CHECK(csv_number(6.7330000000000005) == "6.7330000000000005");
  CHECK(csv_number(-2.5e-300) == "-2.5e-300");
  CHECK(csv_number(std::nan("")) == "null");
  CHECK(csv_number(kInf) == "null");
  CHECK(csv_number(-kInf) == "null");
  // Any finite double reads back bit for bit.
  Rng rng(5);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const double d = std::bit_cast<double>(rng.next_u64());
    if (!std::isfinite(d)) continue;
    ++checked;
    const std::string text = csv_number(d);
    REQUIRE_MESSAGE(same_bits(std::strtod(text.c_str(), nullptr), d), text);
  }
  CHECK(checked > 19000);
}

TEST_CASE("to_toml: a float always reads back as a float") {
  CHECK(to_toml(ParamValue{1.0}) == "1.0");
  CHECK(to_toml(ParamValue{-1.0}) == "-1.0");
  CHECK(to_toml(ParamValue{0.0005}) == "0.0005");
  CHECK(to_toml(ParamValue{1e16}) == "1e+16");
  CHECK(to_toml(ParamValue{kInf}) == "inf");
  CHECK(to_toml(ParamValue{std::nan("")}) == "nan");
  CHECK(to_toml(ParamValue{std::int64_t{3}}) == "3");
  CHECK(to_toml(ParamValue{std::vector<double>{1.0, 0.25}}) == "[1.0, 0.25]");
}

TEST_CASE("summary.json: keys in order, numbers read back exactly, non-finite as null") {
  const Scenario s = test::scenario_from("[federation]\nn_agents = 2\n");
  RunResult r;
  r.win_ratio = 1.0 / 3.0;
  r.train_win_ratio = 0.1;
  r.p_sa = 4.9406564584124654e-324;  // the smallest subnormal
  r.consensus_std = std::nan("");
  r.consensus_norm = kInf;
  r.sim_time_seconds = 1.7976931348623157e308;
  r.events = std::numeric_limits<std::uint64_t>::max();
  r.fingerprint = "ab\x01\"\\";
  AgentSummary a;
  a.role = "honest";
  a.environment = "maze\xff";  // not UTF-8
  a.win_ratio = -0.0;
  r.agents.push_back(a);
  const std::string text = summary_json(s, r);
  REQUIRE(text.back() == '\n');
  const Json j = Json::parse(text);

  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  REQUIRE(keys.size() > 10);
  CHECK(std::vector<std::string>(keys.begin(), keys.begin() + 10) ==
        std::vector<std::string>{"fedrl_version", "fingerprint_epoch", "allocator", "scenario",
                                 "name", "seed", "config", "win_ratio", "train_win_ratio",
                                 "baseline_win_ratio"});
  CHECK(j["fingerprint_epoch"] == 1);
  CHECK(j["allocator"] == "glibc");  // the test binary is not linked with mimalloc
  CHECK(keys.back() == "params_fingerprint");
  // Config sections and their keys sorted.
  std::vector<std::string> sections;
  for (const auto& [k, v] : j["config"].items()) sections.push_back(k);
  CHECK(std::is_sorted(sections.begin(), sections.end()));
  CHECK(j["config"]["federation"]["n_agents"] == 2);
  CHECK(j["config"]["learner"]["gamma"].is_number_float());  // 0.95, written as a float

  CHECK(same_bits(j["win_ratio"].get<double>(), 1.0 / 3.0));
  CHECK(same_bits(j["train_win_ratio"].get<double>(), 0.1));
  CHECK(same_bits(j["p_sa"].get<double>(), 4.9406564584124654e-324));
  CHECK(same_bits(j["sim_time_seconds"].get<double>(), 1.7976931348623157e308));
  CHECK(same_bits(j["agents"][0]["win_ratio"].get<double>(), -0.0));
  CHECK(j["baseline_win_ratio"].is_null());
  CHECK(j["consensus_std"].is_null());
  CHECK(j["consensus_norm"].is_null());
  CHECK(j["detection"].is_null());
  CHECK(j["events"].get<std::uint64_t>() == std::numeric_limits<std::uint64_t>::max());
  CHECK(j["fingerprint"] == "ab\x01\"\\");
  CHECK(j["agents"][0]["environment"] == "maze\xef\xbf\xbd");  // U+FFFD
  CHECK(text.find("\"consensus_std\": null,\n") != std::string::npos);
  // Sections in sorted order: "acrobot" (a task's keys) first.
  CHECK(text.find("\n  \"config\": {\n    \"acrobot\": {\n") != std::string::npos);
}

TEST_CASE("sample_stats: the Student-t 95% half-width, worked by hand") {
  // {1, 2, 3}: mean 2, s = 1, t_{0.975, 2} = 4.302653 (t table), 4.302653 / sqrt(3) = 2.484138.
  const SampleStats a = sample_stats({1.0, 2.0, 3.0});
  CHECK(a.n == 3);
  CHECK(a.mean == 2.0);
  CHECK(a.std == 1.0);
  REQUIRE(a.ci95.has_value());
  CHECK(*a.ci95 == doctest::Approx(2.484138).epsilon(1e-6));
  // {0, 10}: s = sqrt(50), t_{0.975, 1} = 12.706205, 12.706205 * sqrt(50) / sqrt(2) = 63.531024.
  const SampleStats b = sample_stats({0.0, 10.0});
  REQUIRE(b.ci95.has_value());
  CHECK(*b.ci95 == doctest::Approx(63.531024).epsilon(1e-6));
  // Five equal values: no spread, a zero-width interval.
  const SampleStats c = sample_stats({0.5, 0.5, 0.5, 0.5, 0.5});
  CHECK(c.n == 5);
  REQUIRE(c.ci95.has_value());
  CHECK(*c.ci95 == 0.0);
  // One value or none: no interval.
  const SampleStats d = sample_stats({1.0});
  CHECK(d.n == 1);
  CHECK(d.mean == 1.0);
  CHECK_FALSE(d.ci95.has_value());
  CHECK(sample_stats({}).n == 0);
  CHECK_FALSE(sample_stats({}).ci95.has_value());
}

TEST_CASE("write_file_atomic: two writers of one file at once (two merges of a shared folder)") {
  // Each writer renames its own temporary file into place: every read sees one writer's whole
  // content, no write fails, and no temporary file is left. (With one temporary name for both,
  // a writer truncates the other's file or finds it already renamed away.)
  namespace fs = std::filesystem;
  const test::TempDir dir;
  const std::string path = (dir.path / "results.csv").string();
  const std::string a(200000, 'a'), b(100000, 'b');
  std::atomic<int> failures{0}, torn{0};
  auto writer = [&](const std::string& content) {
    for (int k = 0; k < 200; ++k) {
      try {
        write_file_atomic(path, content);
      } catch (const std::exception&) {
        ++failures;
      }
      std::ifstream f(path, std::ios::binary);
      const std::string read((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      if (!f.good() && !f.eof()) ++torn;
      if (read != a && read != b) ++torn;
    }
  };
  std::thread t1(writer, a), t2(writer, b);
  t1.join();
  t2.join();
  CHECK(failures == 0);
  CHECK(torn == 0);
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);
}

TEST_CASE("metrics: p_sa, mean_params and element_std on values worked by hand") {
  // p_sa = 1 - with / baseline: 0.2 of 0.8 lost 3/4 of the win ratio; none without a baseline.
  CHECK(*probability_successful_attack(0.2, 0.8) == doctest::Approx(0.75).epsilon(1e-15));
  CHECK(*probability_successful_attack(0.8, 0.8) == 0.0);
  CHECK(*probability_successful_attack(1.0, 0.5) == -1.0);  // the attack helped: negative
  CHECK_FALSE(probability_successful_attack(0.3, 0.0).has_value());
  // (1, 2, 3) and (3, 6, -3): mean (2, 4, 0).
  Params a(3), b(3);
  a << 1, 2, 3;
  b << 3, 6, -3;
  const Params m = mean_params({&a, &b});
  CHECK(m == (Params(3) << 2, 4, 0).finished());
  CHECK(mean_params({}).size() == 0);
  // (2, 4, 0): mean 2, squared deviations 0, 4, 4: population std sqrt(8/3).
  CHECK(element_std(m) == doctest::Approx(std::sqrt(8.0 / 3.0)).epsilon(1e-15));
  CHECK(element_std((Params(4) << 5, 5, 5, 5).finished()) == 0.0);
  CHECK(element_std(Params()) == 0.0);
}

TEST_CASE("apply_baseline: the twin's win ratio and p_sa; autonav's from the safe flight") {
  RunResult r, twin;
  r.win_ratio = 0.1;
  twin.win_ratio = 0.4;
  apply_baseline(r, twin);
  CHECK(*r.baseline_win_ratio == 0.4);
  CHECK(*r.p_sa == doctest::Approx(0.75).epsilon(1e-15));
  CHECK_FALSE(r.baseline_mean_safe_flight.has_value());
  // A twin that wins nothing gives no p_sa.
  RunResult z;
  twin.win_ratio = 0.0;
  apply_baseline(z, twin);
  CHECK(*z.baseline_win_ratio == 0.0);
  CHECK_FALSE(z.p_sa.has_value());
  // AutoNav: p_sa from MSF (12 m of 48 m flown: p_sa 0.75), not from the win ratios.
  RunResult n, nt;
  n.win_ratio = 0.5;
  nt.win_ratio = 0.5;
  n.mean_safe_flight = 12.0;
  nt.mean_safe_flight = 48.0;
  apply_baseline(n, nt);
  CHECK(*n.baseline_mean_safe_flight == 48.0);
  CHECK(*n.p_sa == 0.75);
}

TEST_CASE("run_scenario wires the honest twin: p_sa from the twin's own run") {
  const Scenario s = test::scenario_from(
      "[run]\nepisodes = 60\neval_episodes = 20\nbaseline = true\n"
      "[federation]\nn_agents = 4\nalpha_t = 10\n"
      "[env]\nmazes = [\"maze00\", \"maze01\", \"maze02\", \"maze03\"]\n"
      "[learner]\nlr = 0.5\nnormalize_returns = true\n"
      "[adversary]\nagents = [0]\nattack = \"random\"\n");
  const RunResult r = run_scenario(s);
  const RunResult twin = run_once(s.honest_twin());
  REQUIRE(twin.win_ratio > 0.0);
  CHECK(*r.baseline_win_ratio == twin.win_ratio);
  CHECK(*r.p_sa == 1.0 - r.win_ratio / twin.win_ratio);
  CHECK(r.win_ratio != twin.win_ratio);
  // Without run.baseline, or without adversaries, no twin runs.
  CHECK_FALSE(run_scenario(test::scenario_from("[run]\nepisodes = 3\n[federation]\nn_agents = 2\n"
                                               "[adversary]\nagents = [0]\n"))
                  .p_sa.has_value());
}

TEST_CASE("policy_disagreement: TV distance over visited states, the header's example") {
  Params init = Params::Zero(6), a(6), b(6);
  a << 0, 0, std::log(3.0), 0, 1, 1;
  b << 0, 0, 0, 0, 2, 2;
  const auto d = policy_disagreement({&a, &b}, init, 2);
  REQUIRE(d.has_value());
  CHECK(d->visited_states == 2);
  CHECK(d->mean_tv == doctest::Approx(0.125).epsilon(1e-15));
  // The consensus std counts what softmax ignores: the mean (0, 0, 0.5 ln 3, 0, 1.5, 1.5) has
  // its largest deviations in state 2, where the policies act alike.
  CHECK(element_std(mean_params({&a, &b})) > 0.5);
  // Three policies: pairs averaged. One state, two actions: (1, 0), (0, 1), (0, 0) from (0, 0):
  // p = (s, 1 - s), (1 - s, s), (0.5, 0.5) with s = 1 / (1 + e^-1); TV: |2s - 1|, |s - 0.5|,
  // |s - 0.5|, mean (4/3)(s - 0.5).
  Params x(2), y(2), z = Params::Zero(2);
  x << 1, 0;
  y << 0, 1;
  const double sg = 1.0 / (1.0 + std::exp(-1.0));
  CHECK(policy_disagreement({&x, &y, &z}, Params::Zero(2), 2)->mean_tv ==
        doctest::Approx(4.0 / 3.0 * (sg - 0.5)).epsilon(1e-14));
  // Identical policies: 0; nothing visited, or one policy: none.
  CHECK(policy_disagreement({&a, &a}, init, 2)->mean_tv == 0.0);
  CHECK_FALSE(policy_disagreement({&init, &init}, init, 2).has_value());
  CHECK_FALSE(policy_disagreement({&a}, init, 2).has_value());
}

TEST_CASE("policy_disagreement: the sorted-gap sum equals the sum over every pair") {
  // Seven policies, three states of four actions (state 1 left at the initial row), parameters
  // from a fixed integer sequence; the pairs summed here by brute force, softmax written out.
  const int n = 7, actions = 4, states = 3;
  std::vector<Params> ps(n, Params::Zero(states * actions));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < states * actions; ++j)
      if (j / actions != 1) ps[i][j] = static_cast<double>((i * 37 + j * 11) % 13) / 4.0 - 1.5;
  ps[3] = ps[5];  // two policies alike: a zero gap
  std::vector<const Params*> view;
  for (const Params& p : ps) view.push_back(&p);
  auto pi = [&](int i, int st, int a) {
    double z = 0.0;
    for (int b = 0; b < actions; ++b) z += std::exp(ps[i][st * actions + b]);
    return std::exp(ps[i][st * actions + a]) / z;
  };
  double want = 0.0;
  for (int st : {0, 2}) {
    double tv = 0.0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        for (int a = 0; a < actions; ++a) tv += 0.5 * std::abs(pi(i, st, a) - pi(j, st, a));
    want += tv / (n * (n - 1) / 2) / 2;
  }
  const auto d = policy_disagreement(view, Params::Zero(states * actions), actions);
  REQUIRE(d.has_value());
  CHECK(d->visited_states == 2);
  CHECK(d->mean_tv == doctest::Approx(want).epsilon(1e-12));
  CHECK(want > 0.05);
}
