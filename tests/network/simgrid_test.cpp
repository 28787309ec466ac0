// The simgrid network model: the star's fair sharing, platform files, outages, co-simulation
// timing. Each case runs in a forked child: a process can hold one simgrid network (see
// network/README.md).
#include <doctest/doctest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "engine/input_error.hpp"
#include "engine/params.hpp"
#include "engine/process.hpp"
#include "engine/rng.hpp"
#include "engine/simulation.hpp"
#include "network/analytic_network.hpp"
#include "network/link_params.hpp"
#include "network/network_model.hpp"
#include "network/network_params.hpp"
#include "network/network_spec.hpp"
#include "network/network_util.hpp"
#include "network/platform_scan.hpp"
#include "network/simgrid_module.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"
#include "test_util.hpp"

using namespace fedrl;
using namespace fedrl::nettest;

TEST_CASE("simgrid star: k simultaneous uploads share the server link fairly") {
  SIMGRID_BOTH_PATHS();
  const std::string out = in_child([] {
    const int k = 4;
    NetworkSpec s = spec_for(k, "simgrid", "0.01", "1e8");
    s.server_bandwidth = 1e6;
    s.server_latency = 0.005;
    auto net = make_network(s, k, 1);
    std::vector<Message> ms;
    for (int i = 0; i < k; ++i) ms.push_back(msg(i, kServerNode, 1000000));
    // Then one download alone: latency + B / W.
    ms.push_back(msg(kServerNode, 0, 500000));
    std::vector<Time> at(k, 0);
    at.push_back(from_seconds(10));
    const Outcome o = run_messages(*net, ms, at);
    std::string r = times(o.delivered);
    // A second simgrid network in the same process is refused.
    try {
      make_network(s, k, 1);
      r += "| second accepted";
    } catch (const InputError& e) {
      r += std::string("| ") +
           (std::string(e.what()).find("network.model") == 0 ? "refused" : e.what());
    }
    return r;
  });
  // latency 0.01 + 0.005, then 4 MB through 1 MB/s: 4 s for everyone.
  const Time all = from_seconds(0.015 + 4.0);
  const Time down = from_seconds(10 + 0.015 + 0.5);
  CHECK(out == times({all, all, all, all, down}) + "| refused");
}

TEST_CASE("simgrid star: unequal sizes finish in fair-sharing order; same seed same times") {
  SIMGRID_BOTH_PATHS();
  auto run = [](std::uint64_t seed) {
    return in_child([seed] {
      NetworkSpec s = spec_for(3, "simgrid", "uniform(0.001,0.01)", "1e8");
      s.server_bandwidth = 1e6;
      auto net = make_network(s, 3, seed);
      const Outcome o = run_messages(*net,
                                     {msg(0, kServerNode, 1000000), msg(1, kServerNode, 2000000),
                                      msg(2, kServerNode, 3000000)},
                                     {0, 0, 0});
      return times(o.delivered);
    });
  };
  const std::string a = run(21);
  CHECK(a == run(21));
  CHECK(a != run(22));
  // With equal latencies the shares are exact: 3 flows at 1/3 MB/s until 3 s (the 1 MB one
  // ends), then 2 at 1/2 until 5 s, then 1 alone until 6 s.
  const std::string exact = in_child([] {
    NetworkSpec s = spec_for(3, "simgrid", "0", "1e8");
    s.server_bandwidth = 1e6;
    auto net = make_network(s, 3, 1);
    const Outcome o = run_messages(
        *net,
        {msg(0, kServerNode, 1000000), msg(1, kServerNode, 2000000), msg(2, kServerNode, 3000000)},
        {0, 0, 0});
    return times(o.delivered);
  });
  CHECK(exact == times({from_seconds(3), from_seconds(5), from_seconds(6)}));
}

TEST_CASE("simgrid star: simultaneous downloads are each bound by their own downlink") {
  SIMGRID_BOTH_PATHS();
  const std::string out = in_child([] {
    NetworkSpec s = spec_for(3, "simgrid", "0.01", "1e6");
    s.server_bandwidth = 1e9;
    auto net = make_network(s, 3, 1);
    const Outcome o = run_messages(
        *net,
        {msg(kServerNode, 0, 1000000), msg(kServerNode, 1, 1000000), msg(kServerNode, 2, 500000)},
        {0, 0, 0});
    return times(o.delivered);
  });
  // 1 MB through a 1 MB/s downlink: 1 s after the 10 ms latency; the server link (1 GB/s,
  // shared by 3) never binds.
  CHECK(out == times({from_seconds(1.01), from_seconds(1.01), from_seconds(0.51)}));
}

TEST_CASE("simgrid star: an upload crosses its agent's uplink, a download its downlink") {
  SIMGRID_BOTH_PATHS();
  // Links drawn per direction (uniform latency and bandwidth): one transfer alone on each takes
  // its own link's latency + B / W (a flow's rate is its route's least bandwidth; the server
  // link's is 1 TB/s).
  const std::uint64_t seed = 3;
  const Dist lat = *parse_dist("uniform(0.001,0.05)");
  const Dist bw = *parse_dist("uniform(1e6,4e6)");
  const std::string out = in_child([&] {
    NetworkSpec s = spec_for(2, "simgrid", "uniform(0.001,0.05)", "uniform(1e6,4e6)");
    s.server_bandwidth = 1e12;
    auto net = make_network(s, 2, seed);
    return times(
        run_messages(*net, {msg(0, kServerNode, 100000), msg(kServerNode, 1, 100000)}, {0, 0})
            .delivered);
  });
  const LinkDraw up = draw_link(lat, bw, seed, 0, true);
  const LinkDraw down = draw_link(lat, bw, seed, 1, false);
  const LinkDraw down0 = draw_link(lat, bw, seed, 0, false);
  const LinkDraw up1 = draw_link(lat, bw, seed, 1, true);
  auto took = [](const LinkDraw& l) { return l.latency + 100000 / l.bandwidth; };
  REQUIRE(std::abs(took(up) - took(down0)) > 1e-6);  // the two directions differ
  REQUIRE(std::abs(took(down) - took(up1)) > 1e-6);
  std::istringstream in(out);
  Time t0 = 0, t1 = 0;
  in >> t0 >> t1;
  CHECK(std::llabs(t0 - from_seconds(took(up))) <= 1);
  CHECK(std::llabs(t1 - from_seconds(took(down))) <= 1);
}

TEST_CASE("simgrid platform file: agents mapped to hosts share the file's links") {
  SIMGRID_BOTH_PATHS();
  const std::string platform =
      std::string(FEDRL_SOURCE_DIR) + "/scenarios/examples/platform-campus.xml";
  const std::string out = in_child([&] {
    NetworkSpec s = spec_for(3, "simgrid", "0", "1");
    s.platform = platform;
    s.hosts = {"edge-0", "edge-1", "edge-2"};
    auto net = make_network(s, 3, 1);
    std::vector<Message> ms;
    for (int i = 0; i < 3; ++i) ms.push_back(msg(i, kServerNode, 1000000));
    return times(run_messages(*net, ms, {0, 0, 0}).delivered);
  });
  // 10 ms + 5 ms of latency, then 3 MB through the 1 MB/s WAN link.
  const Time t = from_seconds(3.015);
  CHECK(out == times({t, t, t}));
  const std::string bad = in_child([&] {
    NetworkSpec s = spec_for(3, "simgrid", "0", "1");
    s.platform = platform;
    s.hosts = {"edge-0", "edge-9", "edge-2"};
    make_network(s, 3, 1);
    return std::string("accepted");
  });
  CHECK(bad.find("exception: network.hosts: expected a host of") == 0);
  CHECK(bad.find("found \"edge-9\"") != std::string::npos);
}

TEST_CASE("simgrid star: outages fail comms in flight; reliable resends, lossy gives up") {
  SIMGRID_BOTH_PATHS();
  auto run = [](bool reliable) {
    return in_child([reliable] {
      NetworkSpec s = spec_for(2, "simgrid", "0.01", "1e6");
      s.server_bandwidth = 1e9;
      s.reliable = reliable;
      s.outages = {*parse_outage("agent:0@0.5-1"), *parse_outage("uplink:1@0-2")};
      auto net = make_network(s, 2, 1);
      const Outcome o =
          run_messages(*net, {msg(0, kServerNode, 1000000), msg(1, kServerNode, 1000)}, {0, 0});
      return times(o.delivered) + "| " + times(o.lost) + "| " +
             std::to_string(net->stats().retransmissions);
    });
  };
  // Agent 0: fails at 0.5 in flight, resent at 1.0, arrives 1.0 + 0.01 + 1 s. Agent 1: sent into
  // its uplink's outage, resent at 2.
  CHECK(run(true) ==
        times({from_seconds(2.01), from_seconds(2.011)}) + "| " + times({-1, -1}) + "| 2");
  CHECK(run(false) == times({-1, -1}) + "| " + times({from_seconds(0.5), 0}) + "| 0");
}

TEST_CASE(
    "simgrid module: loaded at run time; a missing module is refused naming where it looked") {
  // In a child that has not loaded the module yet, with the module named by `path`.
  auto refusal = [](const std::string& path) {
    return in_child([path] {
      setenv(kSimgridModuleEnv, path.c_str(), 1);
      try {
        make_network(spec_for(2, "simgrid", "0.01", "1e6"), 2, 1);
        return std::string("accepted");
      } catch (const InputError& e) {
        return std::string(e.what());
      }
    });
  };
  const std::string missing = refusal("/nonexistent/dir/libfedrl_simgrid.so");
  CHECK(missing.find("network.model: expected the SimGrid module libfedrl_simgrid.so") == 0);
  CHECK(missing.find("looked in: /nonexistent/dir/libfedrl_simgrid.so;") != std::string::npos);
  CHECK(missing.find("set FEDRL_SIMGRID_MODULE") != std::string::npos);
  // A file that is not a module.
  const std::string broken = refusal(std::string(FEDRL_SOURCE_DIR) + "/README.md");
  CHECK(broken.find("network.model: expected a loadable SimGrid module") == 0);
  // Without the variable the search starts next to the executable, then ../lib/fedrl.
  const std::string dir = in_child([] {
    unsetenv(kSimgridModuleEnv);
    std::string r;
    for (const auto& c : simgrid_module_candidates()) r += c + "\n";
    return r;
  });
  CHECK(dir.find(executable_dir() + "/libfedrl_simgrid.so\n" + executable_dir() +
                 "/../lib/fedrl/libfedrl_simgrid.so\n") == 0);
}

TEST_CASE("simgrid: a delivery just before a kernel event runs before it, at its own time") {
  SIMGRID_BOTH_PATHS();
  // Agent 0 sends 999,998 bytes through a 1 MB/s link with no latency: complete at 0.999998 s,
  // 2 us before a kernel event at 1.0 s. Agent 1's transfer ends its latency phase at 0.999993 s, a
  // SimGrid step that is no completion; SimGrid 3.32's run_until(1.0) ends any step within 1e-5 s
  // of its target, so without going on, agent 0's delivery would come after the 1.0 s event.
  const std::string out = in_child([] {
    NetworkSpec s = spec_for(2, "simgrid", "0", "1e6");
    s.latency[1] = *parse_dist("0.999993");
    s.server_bandwidth = 1e12;
    auto net = make_network(s, 2, 1);
    Simulation sim;
    std::string log;
    auto send = [&](int agent, std::uint64_t bytes) {
      net->send(
          sim, msg(agent, kServerNode, bytes),
          [&, agent](const Message&) {
            log += std::to_string(agent) + "@" + std::to_string(sim.now()) + " ";
          },
          [&](const Message&) { log += "lost "; });
    };
    sim.schedule_at(0, [&] {
      send(0, 999998);
      send(1, 1000000);
    });
    sim.schedule_at(from_seconds(1.0), [&] { log += "event@" + std::to_string(sim.now()) + " "; });
    sim.run();
    return log;
  });
  CHECK(out == "0@999998000 event@1000000000 1@1999993000 ");
}
