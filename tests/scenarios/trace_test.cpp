// Device and availability traces: the offline-window arithmetic, the CSV files (every bad file
// refused with its file, line and column), the agent-to-client mapping, and the simulated times
// of runs driven by traces, worked out by hand.
#include <doctest/doctest.h>
#include <fmt/core.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "experiments/runner.hpp"
#include "network/availability.hpp"
#include "scenarios/traces.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {

Time s(double seconds) { return from_seconds(seconds); }

const std::string kBad = std::string(FEDRL_TEST_DATA_DIR) + "/bad/traces/";

std::string device_error(const std::string& name) {
  return test::input_error_of([&] { load_device_trace(kBad + name); });
}
std::string availability_error(const std::string& name, double period = 0) {
  return test::input_error_of([&] { load_availability_trace(kBad + name, period); });
}

// Two agents, one step per episode (env.max_steps = 1), on the analytic network; clients a and b
// of the device trace: 1 s per step, 2 s per update, latency 0.5 s, links fast enough that a
// message takes 0.5 s (its 1360 bytes take 1.4e-12 s: 0 ns on the clock).
std::string two_agents(const test::TempDir& d, const std::string& rounds, const std::string& avail,
                       double period) {
  const std::string dev = d.file(
      "dev.csv",
      "client_id,step_time_s,update_time_s,upload_bytes_per_s,download_bytes_per_s,latency_s\n"
      "a,1,2,1e15,1e15,0.5\nb,1,2,1e15,1e15,0.5\n");
  std::string t =
      "[run]\nepisodes = 2\neval_episodes = 1\n[env]\nmax_steps = 1\n"
      "[federation]\nn_agents = 2\naggregation_time = 0\ndeadline = 1\nrounds = \"" +
      rounds + "\"\n[timing]\ndevice_trace = \"" + dev +
      "\"\n[network]\nmodel = \"analytic\"\nretransmit_timeout = 0.2\n";
  if (!avail.empty())
    t += "availability_trace = \"" + d.file("avail.csv", avail) +
         "\"\navailability_period = " + std::to_string(period) + "\n";
  return t;
}

// (agent, episode) -> when the episode ended, in s.
std::map<std::pair<int, int>, double> episode_ends(const std::string& toml) {
  const RunResult r = run_once(test::scenario_from(toml));
  std::map<std::pair<int, int>, double> out;
  for (const EpisodeRecord& e : r.episodes) {
    CHECK(e.steps == 1);
    out[{e.agent, e.episode}] = to_seconds(e.sim_time);
  }
  return out;
}
}  // namespace

TEST_CASE("availability: online_at, finish and overlap of windows that happen once") {
  Availability a;
  a.offline = {{{s(2), s(5)}, {s(5), s(6)}, {s(10), s(12)}}, {}};
  CHECK_FALSE(a.empty());
  CHECK(a.online_at(0, s(1)) == s(1));
  CHECK(a.online_at(0, s(2)) == s(6));  // [2, 5) and [5, 6) touch: one stretch
  CHECK(a.online_at(0, s(5.5)) == s(6));
  CHECK(a.online_at(0, s(12)) == s(12));  // windows are [from, to)
  CHECK(a.online_at(1, s(3)) == s(3));    // no windows: always online
  CHECK(a.online_at(7, s(3)) == s(3));    // no entry: always online
  // 4 s of work from 0: 2 s until 2, offline until 6, 2 s more: 8.
  CHECK(a.finish(0, 0, s(4)) == s(8));
  CHECK(a.finish(0, 0, s(2)) == s(2));      // done as the window opens
  CHECK(a.finish(0, s(3), s(1)) == s(7));   // begun offline: starts at 6
  CHECK(a.finish(0, s(7), s(5)) == s(14));  // 3 s to 10, offline to 12, 2 s more
  CHECK(a.finish(1, s(7), s(5)) == s(12));
  CHECK(a.overlap(0, s(0), s(1.9)) == std::nullopt);
  CHECK(a.overlap(0, s(0), s(2)) == s(5));  // a message arriving as the window opens fails
  CHECK(a.overlap(0, s(4), s(11)) == s(12));
  CHECK(a.overlap(0, s(12), s(100)) == std::nullopt);
}

TEST_CASE("availability: windows repeating with a period, across its end") {
  Availability a;
  a.period = s(10);
  a.offline = {{{s(0), s(1)}, {s(8), s(10)}}};
  CHECK(a.online_at(0, s(9)) == s(11));  // [8, 10) then [10, 11): one stretch
  CHECK(a.online_at(0, s(20.5)) == s(21));
  CHECK(a.online_at(0, s(25)) == s(25));
  CHECK(a.finish(0, s(7), s(3)) == s(13));   // 1 s to 8, offline to 11, 2 s more
  CHECK(a.finish(0, s(1), s(25)) == s(35));  // 7 s a period: 1-8, 11-18, 21-28, 31-35
  CHECK(a.overlap(0, s(7.5), s(8)) == s(10));
  CHECK(a.overlap(0, s(25), s(27.9)) == std::nullopt);
  CHECK(a.overlap(0, s(25), s(31)) == s(31));  // [28, 30) and [30, 31)
}

TEST_CASE("device trace: the rows as written, header columns in any order, comments skipped") {
  test::TempDir d;
  const DeviceTrace t = load_device_trace(
      d.file("dev.csv",
             "# a comment\nlatency_s, client_id,step_time_s,update_time_s,upload_bytes_per_s,"
             "download_bytes_per_s\r\n\n0.03,phone-1,0.002,0.02,1.25e5,1.25e7\n0,x,0,0,1,2\n"));
  REQUIRE(t.rows.size() == 2);
  CHECK(t.rows[0].client == "phone-1");
  CHECK(t.rows[0].step_time == 0.002);
  CHECK(t.rows[0].update_time == 0.02);
  CHECK(t.rows[0].upload == 1.25e5);
  CHECK(t.rows[0].download == 1.25e7);
  CHECK(t.rows[0].latency == 0.03);
  CHECK(t.index.at("x") == 1);
}

TEST_CASE("bad trace files: file, line, column, column name, expected and found") {
  CHECK(device_error("missing-column.csv") ==
        kBad +
            "missing-column.csv:2:1: expected a header of the columns client_id, step_time_s, "
            "update_time_s, upload_bytes_per_s, download_bytes_per_s, latency_s, found no column "
            "\"latency_s\"");
  CHECK(device_error("negative-time.csv") ==
        kBad +
            "negative-time.csv:4:3: step_time_s: expected a duration in [0, 9223372036] s, "
            "found -0.5");
  CHECK(device_error("non-number.csv") ==
        kBad +
            "non-number.csv:3:11: upload_bytes_per_s: expected a finite decimal number, found "
            "\"fast\"");
  CHECK(device_error("duplicate-client.csv") ==
        kBad +
            "duplicate-client.csv:4:1: client_id: expected one row per client, found \"a\" "
            "again (first at line 3)");
  CHECK(device_error("short-row.csv") ==
        kBad + "short-row.csv:3:18: expected 6 fields (the header's columns), found 5 fields");
  CHECK(device_error("zero-bandwidth.csv") ==
        kBad +
            "zero-bandwidth.csv:3:15: download_bytes_per_s: expected a bandwidth > 0 "
            "(bytes/s), found 0");
  CHECK(availability_error("overlapping-windows.csv") ==
        kBad +
            "overlapping-windows.csv:5:3: offline_from_s: expected windows of one client that "
            "do not overlap, found [15, 30) s of \"a\", which overlaps [10, 20) s of line 3");
  CHECK(availability_error("reversed-window.csv") ==
        kBad +
            "reversed-window.csv:3:6: offline_to_s: expected a time > offline_from_s (10), "
            "found 5");
  CHECK(availability_error("negative-window.csv") ==
        kBad +
            "negative-window.csv:3:3: offline_from_s: expected a time in [0, 9223372036] s "
            "(the clock's range), found -1");
  CHECK(availability_error("unknown-column.csv") ==
        kBad +
            "unknown-column.csv:2:39: expected a header of the columns client_id, "
            "offline_from_s, offline_to_s, found the column \"why\"");
  CHECK(availability_error("always-offline.csv", 100) ==
        kBad +
            "always-offline.csv:3:1: client_id: expected a client online for some of every "
            "period (network.availability_period = 100 s), found \"a\" offline for all of it");
  CHECK(availability_error("always-offline.csv", 0) == "");
  CHECK(availability_error("overlapping-windows.csv", 25) ==
        kBad +
            "overlapping-windows.csv:5:6: offline_to_s: expected a time <= "
            "network.availability_period (25 s: windows repeat with it), found 30");
  CHECK(device_error("no-such.csv") ==
        kBad +
            "no-such.csv: expected a trace file (a readable regular file), found nothing (no such "
            "file or directory)");
}

TEST_CASE("trace text: a byte order mark is skipped; control bytes and long fields shown short") {
  test::TempDir d;
  const AvailabilityTrace t =
      load_availability_trace(d.file("bom.csv",
                                     "\xEF\xBB\xBF"
                                     "client_id,offline_from_s,offline_to_s\na,0,1\n"),
                              0);
  REQUIRE(t.clients.size() == 1);
  CHECK(t.windows[0][0].to == s(1));
  const std::string cr = d.file("cr.csv", "client_id,offline_from_s,offline_to_s\na\r\x01,0,1\n");
  CHECK(test::input_error_of([&] { load_availability_trace(cr, 0); }) ==
        cr + ":2:1: client_id: expected a client id of letters, digits and _ - . :, found "
             "\"a\\x0d\\x01\"");
  const std::string long_id = d.file(
      "long.csv", "client_id,offline_from_s,offline_to_s\n" + std::string(5000, 'x') + "!,0,1\n");
  CHECK(test::input_error_of([&] { load_availability_trace(long_id, 0); }) ==
        long_id + ":2:1: client_id: expected a client id of letters, digits and _ - . :, found \"" +
            std::string(40, 'x') + "\"... (5001 bytes)");
  // Windows of one client may touch ([0, 1) then [1, 2)): one offline stretch, not an overlap.
  const AvailabilityTrace touching = load_availability_trace(
      d.file("touch.csv", "client_id,offline_from_s,offline_to_s\na,1,2\na,0,1\n"), 0);
  REQUIRE(touching.windows[0].size() == 2);
  CHECK(touching.windows[0][0].to == touching.windows[0][1].from);
  // 1e-310 is a number (the nearest double, a subnormal), not "not finite".
  const std::string tiny =
      d.file("tiny.csv", "client_id,offline_from_s,offline_to_s\na,1e-310,1\n");
  CHECK(load_availability_trace(tiny, 0).windows[0][0].from == 0);
}

TEST_CASE("traces in a scenario: unknown clients, mixing with the keys they override, models") {
  const std::string dev = kBad + "devices.csv";
  const std::string base = "[federation]\nn_agents = 2\n[network]\nmodel = \"analytic\"\n";
  CHECK(test::load_error(base + "availability_trace = \"" + kBad + "unknown-client.csv\"\n",
                         {"timing.device_trace=\"" + dev + "\""}) ==
        "test.toml:5: network.availability_trace: " + kBad +
            "unknown-client.csv:4:1: client_id: expected a client of timing.device_trace (" + dev +
            "), found \"zz\"");
  CHECK(test::load_error(base, {"timing.device_trace=\"" + dev + "\"", "timing.step_time=0.1"}) ==
        "--set: timing.step_time: expected no value with timing.device_trace (the trace gives "
        "every agent's step_time_s, update_time_s, upload_bytes_per_s, download_bytes_per_s and "
        "latency_s), found [0.1]");
  CHECK(test::load_error(base, {"timing.device_trace=\"" + kBad + "negative-time.csv\""}) ==
        "--set: timing.device_trace: " + kBad +
            "negative-time.csv:4:3: step_time_s: expected a duration in [0, 9223372036] s, found "
            "-0.5");
  const std::string avail = "network.availability_trace=\"" + kBad + "reversed-window.csv\"";
  CHECK(test::load_error("[network]\nmodel = \"ideal\"\n", {avail})
            .find("--set: network.availability_trace: expected no trace with network.model = "
                  "\"ideal\"") == 0);
  CHECK(test::load_error("[network]\nmodel = \"simgrid\"\n", {avail})
            .find("--set: network.availability_trace: expected no trace with network.model = "
                  "\"simgrid\"") == 0);
  CHECK(test::load_error(base, {"timing.device_trace=\"" + dev + "\"", "federation.n_agents=3"}) ==
        "test.toml: timing.trace_mapping: expected a trace of at least federation.n_agents = 3 "
        "clients for \"by_index\", or a list of 3 client ids, found 2 clients (the default)");
  CHECK(test::load_error(
            base, {"timing.device_trace=\"" + dev + "\"", "timing.trace_mapping=[\"b\",\"q\"]"}) ==
        "--set: timing.trace_mapping: expected client ids of the trace, found \"q\", which it "
        "does not list");
}

TEST_CASE("the agent-to-client mapping: by_index, an explicit list, a seeded sample") {
  test::TempDir d;
  std::string rows =
      "client_id,step_time_s,update_time_s,upload_bytes_per_s,download_bytes_per_s,latency_s\n";
  for (int c = 0; c < 50; ++c) rows += fmt::format("c{},{},1,2,3,0\n", c, c);
  const std::string toml = "[federation]\nn_agents = 4\n[timing]\ndevice_trace = \"" +
                           d.file("dev.csv", rows) + "\"\n[network]\nmodel = \"analytic\"\n";
  CHECK(test::scenario_from(toml).step_time == std::vector<double>{0, 1, 2, 3});
  const Scenario e =
      test::scenario_from(toml, {"timing.trace_mapping=[\"c7\",\"c7\",\"c0\",\"c49\"]"});
  CHECK(e.step_time == std::vector<double>{7, 7, 0, 49});
  CHECK(e.network.bandwidth[2].a == 2.0);
  CHECK(e.network.bandwidth_down[2].a == 3.0);
  const auto sample = [&](int seed) {
    return test::scenario_from(
               toml, {"timing.trace_mapping=\"seeded_sample\"", "run.seed=" + std::to_string(seed)})
        .step_time;
  };
  CHECK(sample(1) == sample(1));  // the run seed alone decides
  CHECK(sample(1) != sample(2));
  for (int seed = 1; seed <= 20; ++seed) {
    const auto v = sample(seed);
    CHECK(std::set<double>(v.begin(), v.end()).size() == 4);  // distinct clients
  }
}

TEST_CASE("trace timing: an offline agent pauses its episode, and sync rounds wait for it") {
  test::TempDir d;
  // Without availability: episodes end at 3 s; updates arrive at 3.5 s, replies at 4 s; the
  // second episodes run 4 -> 7 s.
  auto t = episode_ends(two_agents(d, "sync", "", 0));
  CHECK(t.at({0, 1}) == doctest::Approx(3.0).epsilon(1e-8));
  CHECK(t.at({1, 2}) == doctest::Approx(7.0).epsilon(1e-8));
  // b offline in [1, 4): its first episode runs 0 -> 1 and 4 -> 6 s; its update arrives at
  // 6.5 s; the sync round waits for it; replies arrive at 7 s; second episodes 7 -> 10 s.
  t = episode_ends(two_agents(d, "sync", "client_id,offline_from_s,offline_to_s\nb,1,4\n", 0));
  CHECK(t.at({0, 1}) == doctest::Approx(3.0).epsilon(1e-8));
  CHECK(t.at({1, 1}) == doctest::Approx(6.0).epsilon(1e-8));
  CHECK(t.at({0, 2}) == doctest::Approx(10.0).epsilon(1e-8));
  CHECK(t.at({1, 2}) == doctest::Approx(10.0).epsilon(1e-8));
}

TEST_CASE("trace timing: deadline rounds close without an offline agent") {
  test::TempDir d;
  // a's update opens round 1 at 3.5 s; it closes at 4.5 s without b; a's reply arrives at 5 s,
  // its second episode ends at 8 s. b's update (6.5 s) is late: answered at once, its reply
  // arrives at 7 s, its second episode ends at 10 s.
  const auto t =
      episode_ends(two_agents(d, "deadline", "client_id,offline_from_s,offline_to_s\nb,1,4\n", 0));
  CHECK(t.at({0, 2}) == doctest::Approx(8.0).epsilon(1e-8));
  CHECK(t.at({1, 1}) == doctest::Approx(6.0).epsilon(1e-8));
  CHECK(t.at({1, 2}) == doctest::Approx(10.0).epsilon(1e-8));
}

TEST_CASE("trace timing: messages in flight to an offline agent wait for it; periods repeat") {
  test::TempDir d;
  // b offline in [3.2, 3.8): its update (sent at 3 s, in flight to 3.5 s) is resent when b is
  // back, at max(3 + 0.2, 3.8) = 3.8 s, and arrives at 4.3 s; replies arrive at 4.8 s; the
  // second episodes end at 7.8 s.
  auto t =
      episode_ends(two_agents(d, "sync", "client_id,offline_from_s,offline_to_s\nb,3.2,3.8\n", 0));
  CHECK(t.at({0, 2}) == doctest::Approx(7.8).epsilon(1e-8));
  CHECK(t.at({1, 2}) == doctest::Approx(7.8).epsilon(1e-8));
  // b offline in [1, 4) of every 5 s: its first episode runs 0 -> 1, 4 -> 6 s and ends as
  // [6, 9) opens; its update is resent at 9 s and arrives at 9.5 s; the replies arrive at 10 s;
  // a's second episode ends at 13 s, b's runs 10 -> 11 and 14 -> 16 s.
  t = episode_ends(two_agents(d, "sync", "client_id,offline_from_s,offline_to_s\nb,1,4\n", 5));
  CHECK(t.at({1, 1}) == doctest::Approx(6.0).epsilon(1e-8));
  CHECK(t.at({0, 2}) == doctest::Approx(13.0).epsilon(1e-8));
  CHECK(t.at({1, 2}) == doctest::Approx(16.0).epsilon(1e-8));
}

TEST_CASE("periodic availability: a client online too briefly for the largest message is refused") {
  // A message of 1360 bytes over links of 0.01 s latency and 1.36e5 bytes/s takes
  // 0.01 + 1360 / 1.36e5 = 0.02 s (20,000,000 ns). Client a is online [0, L) of every 1 s period:
  // at L = 0.02 s a message sent at 0 arrives as a goes offline (the window holds the arrival),
  // and every resend meets the next window: refused. 1 ns more and it crosses: it runs.
  test::TempDir d;
  auto scenario = [&](const std::string& online) {
    const std::string trace =
        d.file("a.csv", "client_id,offline_from_s,offline_to_s\nb,0.5,0.6\na," + online + ",1\n");
    return "[run]\nepisodes = 2\neval_episodes = 0\n[federation]\nn_agents = 2\n[network]\n"
           "model = \"analytic\"\nlatency = [\"0.01\"]\nbandwidth = [\"1.36e5\"]\n"
           "availability_trace = \"" +
           trace + "\"\navailability_period = 1.0\n";
  };
  const std::string e = test::load_error(scenario("0.02"));
  CHECK(e.find("network.availability_trace: " + (d.path / "a.csv").string() +
               ":3:1: client_id: expected a client online long enough for the largest message "
               "(1360 bytes) to cross its links, found \"a\" online for at most 0.02 s at a time "
               "(from 0 s in each period of network.availability_period = 1 s), against 0.02 s "
               "for agent 1's uplink") != std::string::npos);
  CHECK(test::load_error(scenario("0.020000001")) == "");
  // The stretch across the period's end counts: offline [0.012, 0.99) leaves [0, 0.012) and
  // [0.99, 1.012) online, only the second long enough (0.022 s).
  const std::string wrap =
      d.file("w.csv", "client_id,offline_from_s,offline_to_s\na,0.012,0.99\nb,0.1,0.2\n");
  CHECK(test::load_error("[federation]\nn_agents = 2\n[network]\nmodel = \"analytic\"\nlatency = "
                         "[\"0.01\"]\nbandwidth = [\"1.36e5\"]\navailability_trace = \"" +
                         wrap + "\"\navailability_period = 1.0\n") == "");
  // Windows that happen once always end: no period, no refusal.
  CHECK(test::load_error("[federation]\nn_agents = 2\n[network]\nmodel = \"analytic\"\nlatency = "
                         "[\"0.01\"]\nbandwidth = [\"1.36e5\"]\navailability_trace = \"" +
                         d.file("once.csv",
                                "client_id,offline_from_s,offline_to_s\nb,0.5,0.6\n"
                                "a,0.001,1\n") +
                         "\"\n") == "");
}
