// Network models: exact analytic delivery times, retransmission and loss, outages, the SimGrid
// star's fair sharing, determinism, and the [network] scenario keys. SimGrid cases run in a
// forked child: a process can hold one simgrid network (see network/README.md).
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

#include "engine/process.hpp"
#include "engine/rng.hpp"
#include "engine/simulation.hpp"
#include "network/analytic_network.hpp"
#include "network/link_params.hpp"
#include "network/network_model.hpp"
#include "network/network_spec.hpp"
#include "network/platform_scan.hpp"
#include "network/simgrid_module.hpp"
#include "engine/input_error.hpp"
#include "engine/params.hpp"
#include "network/network_params.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {

// The simgrid model is loaded as fedrl loads it: dlopen of the module, here named by the
// environment variable (the test binary does not sit next to it).
const bool g_module_named = setenv(kSimgridModuleEnv, FEDRL_SIMGRID_MODULE_PATH, 0) == 0;

// The SimGrid cases run twice (SIMGRID_BOTH_PATHS): comms started from the maestro, and every
// comm a transfer between two actors (the path beyond 1000 comms in flight). Same expected times.
int g_direct_comms = 1000;
#define SIMGRID_BOTH_PATHS()                          \
  SUBCASE("maestro comms") { g_direct_comms = 1000; } \
  SUBCASE("actor transfers") { g_direct_comms = 0; }

NetworkSpec spec_for(int n, const std::string& model, const std::string& latency,
                     const std::string& bandwidth, double jitter = 0.0, double loss = 0.0) {
  NetworkSpec s;
  s.simgrid_direct_comms = g_direct_comms;
  s.model = model;
  s.latency.assign(n, *parse_dist(latency));
  s.bandwidth.assign(n, *parse_dist(bandwidth));
  s.jitter.assign(n, jitter);
  s.loss.assign(n, loss);
  return s;
}

struct Outcome {
  std::vector<Time> delivered;  // per message, -1 if not delivered
  std::vector<Time> lost;       // per message, -1 if not lost
};

// Sends messages[i] (src, dst, bytes) at times at[i] and runs the simulation to the end.
Outcome run_messages(NetworkModel& net, const std::vector<Message>& msgs,
                     const std::vector<Time>& at) {
  Simulation sim;
  Outcome o;
  o.delivered.assign(msgs.size(), -1);
  o.lost.assign(msgs.size(), -1);
  for (std::size_t i = 0; i < msgs.size(); ++i)
    sim.schedule_at(at[i], [&, i] {
      net.send(
          sim, msgs[i], [&, i](const Message&) { o.delivered[i] = sim.now(); },
          [&, i](const Message&) { o.lost[i] = sim.now(); });
    });
  sim.run();
  CHECK_FALSE(sim.has_work());
  return o;
}

Message msg(int src, int dst, std::uint64_t bytes) {
  Message m;
  m.src = src;
  m.dst = dst;
  m.wire_bytes = bytes;
  return m;
}

// Runs `fn` in a forked child and returns what it printed (its return value); the child must
// exit normally.
std::string in_child(const std::function<std::string()>& fn) {
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  std::fflush(nullptr);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    close(fds[0]);
    std::string out;
    try {
      out = fn();
    } catch (const std::exception& e) {
      out = std::string("exception: ") + e.what();
    }
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t w = write(fds[1], out.data() + done, out.size() - done);
      if (w <= 0) _exit(3);
      done += static_cast<std::size_t>(w);
    }
    close(fds[1]);
    _exit(0);
  }
  close(fds[1]);
  std::string out;
  char buf[4096];
  for (ssize_t r; (r = read(fds[0], buf, sizeof buf)) > 0;) out.append(buf, buf + r);
  close(fds[0]);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  return out;
}

std::string times(const std::vector<Time>& v) {
  std::string s;
  for (Time t : v) s += std::to_string(t) + " ";
  return s;
}

}  // namespace

TEST_CASE("link syntax: distributions and outage windows") {
  CHECK(parse_dist("0.25")->a == 0.25);
  CHECK(parse_dist(" uniform(0.01, 0.05) ")->kind == Dist::Kind::kUniform);
  CHECK(parse_dist("lognormal(-4,0.5)")->b == 0.5);
  CHECK(parse_dist("exp(2)")->kind == Dist::Kind::kExp);
  CHECK_FALSE(parse_dist("-1"));
  CHECK_FALSE(parse_dist("uniform(2,1)"));
  CHECK_FALSE(parse_dist("exp(0)"));
  CHECK_FALSE(parse_dist("gauss(1,2)"));
  CHECK_FALSE(parse_dist("uniform(1)"));
  CHECK_FALSE(parse_dist("0.1s"));
  auto o = parse_outage("agent:3@10.0-20.5");
  REQUIRE(o);
  CHECK(o->target == Outage::Target::kAgent);
  CHECK(o->agent == 3);
  CHECK(o->begin == from_seconds(10.0));
  CHECK(o->end == from_seconds(20.5));
  CHECK(o->covers(3, true));
  CHECK(o->covers(3, false));
  CHECK_FALSE(o->covers(2, true));
  auto u = parse_outage("uplink:2@5-6");
  REQUIRE(u);
  CHECK(u->covers(2, true));
  CHECK_FALSE(u->covers(2, false));
  CHECK(parse_outage("server@1e-3-2")->begin == from_seconds(1e-3));
  CHECK_FALSE(parse_outage("agent:3@20-10"));
  CHECK_FALSE(parse_outage("agent:-1@1-2"));
  CHECK_FALSE(parse_outage("node:1@1-2"));
  CHECK_FALSE(parse_outage("agent:1@1"));
  // A distribution is drawn per link from that link's own stream.
  const Dist d = *parse_dist("uniform(1,2)");
  Rng r = Rng::stream(7, 4, "net.link.up");
  CHECK(draw_link(d, d, 7, 4, true).latency == r.uniform(1, 2));
}

TEST_CASE("analytic: delivery at latency + bytes / bandwidth, both directions") {
  AnalyticNetwork net(spec_for(2, "analytic", "0.01", "1e6"), 2, 1);
  const Outcome o = run_messages(
      net, {msg(0, kServerNode, 1000), msg(kServerNode, 1, 250000), msg(1, kServerNode, 1000)},
      {0, milliseconds(3), milliseconds(3)});
  CHECK(o.delivered[0] == milliseconds(11));
  CHECK(o.delivered[1] == milliseconds(3) + milliseconds(10) + milliseconds(250));
  // No sharing: agent 1's upload is not slowed by the download on its other link.
  CHECK(o.delivered[2] == milliseconds(3) + milliseconds(11));
  CHECK(net.stats().delivered == 3);
  CHECK(net.stats().bytes_sent_by[0] == 1000);
  CHECK(net.stats().bytes_received_by[1] == 250000);
  CHECK(net.stats().retransmissions == 0);
}

TEST_CASE("analytic: reliable transport retransmits lost attempts after the timeout") {
  const std::uint64_t seed = 5;
  NetworkSpec s = spec_for(3, "analytic", "0.01", "1e6", 0.0, 0.6);
  s.retransmit_timeout = 0.5;
  AnalyticNetwork net(s, 3, seed);
  // The expected attempts, from agent 2's uplink stream: (jitter draw, loss draw) per attempt.
  Rng r = Rng::stream(seed, 2, "net.msg.up");
  int failures = 0;
  for (;;) {
    r.uniform();
    if (!(r.uniform() < 0.6)) break;
    ++failures;
  }
  const Outcome o = run_messages(net, {msg(2, kServerNode, 2000)}, {0});
  CHECK(net.stats().retransmissions == static_cast<std::uint64_t>(failures));
  CHECK(o.delivered[0] == failures * milliseconds(500) + milliseconds(12));
  CHECK(o.lost[0] == -1);
  // Over many messages some attempts are lost and every message still arrives.
  AnalyticNetwork many(s, 3, seed);
  std::vector<Message> ms(200, msg(1, kServerNode, 100));
  const Outcome all = run_messages(many, ms, std::vector<Time>(200, 0));
  CHECK(many.stats().retransmissions > 100);
  CHECK(many.stats().delivered == 200);
  for (Time t : all.delivered) CHECK(t > 0);
}

TEST_CASE("analytic: lossy transport calls on_lost, once, at the would-be arrival") {
  NetworkSpec s = spec_for(2, "analytic", "0.01", "1e6", 0.0, 0.5);
  s.reliable = false;
  AnalyticNetwork net(s, 2, 9);
  std::vector<Message> ms(100, msg(0, kServerNode, 1000));
  const Outcome o = run_messages(net, ms, std::vector<Time>(100, 0));
  Rng r = Rng::stream(9, 0, "net.msg.up");
  int lost = 0;
  for (int i = 0; i < 100; ++i) {
    r.uniform();
    const bool drop = r.uniform() < 0.5;
    lost += drop ? 1 : 0;
    CHECK(o.lost[i] == (drop ? milliseconds(11) : -1));
    CHECK(o.delivered[i] == (drop ? -1 : milliseconds(11)));
  }
  CHECK(lost > 20);
  CHECK(net.stats().lost == static_cast<std::uint64_t>(lost));
  CHECK(net.stats().delivered == static_cast<std::uint64_t>(100 - lost));
  CHECK(net.stats().retransmissions == 0);
}

TEST_CASE("analytic: outages delay (reliable) or drop (lossy), and runs end") {
  NetworkSpec s = spec_for(2, "analytic", "0.01", "1e6");
  s.retransmit_timeout = 0.2;
  s.outages = {*parse_outage("agent:0@0-5"), *parse_outage("uplink:1@0.5-0.6"),
               *parse_outage("downlink:1@0-100")};
  {
    AnalyticNetwork net(s, 2, 1);
    const Outcome o = run_messages(
        net, {msg(0, kServerNode, 1000), msg(1, kServerNode, 1000000), msg(1, kServerNode, 1000)},
        {milliseconds(100), 0, milliseconds(700)});
    // Sent during agent 0's outage: resent when it ends.
    CHECK(o.delivered[0] == from_seconds(5) + milliseconds(11));
    // In flight (0 .. 1.01 s) when uplink 1 goes down at 0.5: resent at 0.6.
    CHECK(o.delivered[1] == milliseconds(600) + milliseconds(1010));
    // After the window: unaffected; the downlink outage does not touch the uplink.
    CHECK(o.delivered[2] == milliseconds(711));
    CHECK(net.stats().retransmissions == 2);
  }
  {
    s.reliable = false;
    AnalyticNetwork net(s, 2, 1);
    const Outcome o = run_messages(net, {msg(0, kServerNode, 1000), msg(kServerNode, 1, 1000)},
                                   {milliseconds(100), 0});
    CHECK(o.delivered[0] == -1);
    CHECK(o.lost[0] == milliseconds(111));
    CHECK(o.lost[1] == milliseconds(11));
    CHECK(net.stats().lost == 2);
  }
}

TEST_CASE("analytic: same seed same times; links draw independently of the agent count") {
  NetworkSpec s = spec_for(3, "analytic", "uniform(0.01,0.05)", "lognormal(14,0.3)", 0.01);
  auto run = [&](std::uint64_t seed) {
    AnalyticNetwork net(s, 3, seed);
    std::vector<Message> ms;
    for (int i = 0; i < 3; ++i) {
      ms.push_back(msg(i, kServerNode, 5000));
      ms.push_back(msg(kServerNode, i, 5000));
    }
    return run_messages(net, ms, std::vector<Time>(ms.size(), 0)).delivered;
  };
  CHECK(run(3) == run(3));
  CHECK(run(3) != run(4));
  AnalyticNetwork three(s, 3, 11);
  NetworkSpec s5 = spec_for(5, "analytic", "uniform(0.01,0.05)", "lognormal(14,0.3)", 0.01);
  AnalyticNetwork five(s5, 5, 11);
  for (int i = 0; i < 3; ++i)
    for (bool up : {true, false}) {
      CHECK(three.link(i, up).latency == five.link(i, up).latency);
      CHECK(three.link(i, up).bandwidth == five.link(i, up).bandwidth);
    }
  CHECK(three.link(0, true).latency != three.link(1, true).latency);
}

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

TEST_CASE("[network] keys: defaults, per-agent lists and clear errors") {
  const ParamSet d = default_params();
  const NetworkSpec n = build_network_spec(d, 3);
  CHECK(n.model == "ideal");
  CHECK(n.latency.size() == 3);
  CHECK(n.reliable);
  auto spec = [](const std::string& body, int agents) {
    return build_network_spec(params_from_string("[network]\n" + body, "t.toml"), agents);
  };
  const NetworkSpec a = spec(
      "model = \"analytic\"\nlatency = [\"0.01\", \"uniform(0.1,0.2)\"]\n"
      "outages = [\"agent:1@10-20\", \"server@1-2\"]\ntransport = \"reliable\"\n",
      2);
  CHECK(a.latency[1].kind == Dist::Kind::kUniform);
  CHECK(a.outages.size() == 2);
  auto error = [&](const std::string& body, int agents) {
    return test::input_error_of([&] { spec(body, agents); });
  };
  const std::string e1 = error("outages = [\"agent:3@10-5\"]", 4);
  CHECK(e1.find("t.toml:2: network.outages: expected windows") == 0);
  CHECK(e1.find("found \"agent:3@10-5\"") != std::string::npos);
  CHECK(error("outages = [\"agent:7@1-2\"]", 4).find("agent indices in [0, 3]") !=
        std::string::npos);
  CHECK(error("latency = [\"0.1\", \"0.2\"]", 3).find("1 value or 3 values") != std::string::npos);
  CHECK(error("bandwidth = [\"0\"]", 3).find("network.bandwidth: expected a positive") !=
        std::string::npos);
  CHECK(error("latency = [\"fast\"]", 3).find("found \"fast\"") != std::string::npos);
  CHECK(error("loss = [1.0]", 3).find("values < 1") != std::string::npos);
  CHECK(error("model = \"analytic\"\ntransport = \"lossy\"", 3).find("network.transport") !=
        std::string::npos);
  {
    // A simgrid run with an honest twin is accepted: the twin runs in a worker process.
    const std::string text =
        "[run]\nbaseline = true\n[adversary]\nagents = [1]\n[network]\nmodel = \"simgrid\"\n";
    CHECK(build_network_spec(params_from_string(text, "t.toml"), 3).model == "simgrid");
  }
  CHECK(error("model = \"simgrid\"\nplatform = \"missing.xml\"", 3)
            .find("an existing SimGrid platform file") != std::string::npos);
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

TEST_CASE("platform scan: start tags, attributes and lines; comments and declarations skipped") {
  const std::string xml =
      "<?xml version='1.0'?>\n"
      "<!DOCTYPE platform SYSTEM \"x.dtd\">\n"
      "<!-- <link id=\"ghost\"/>\n"
      "  over two lines -->\n"
      "<platform version=\"4.1\">\n"
      "  <link id = 'l1' bandwidth=\"1MBps\"\n"
      "        latency=\"1ms\"/>\n"
      "  <host id=\"a b\"></host>\n"
      "</platform>\n";
  const std::vector<PlatformTag> t = scan_platform_tags(xml);
  REQUIRE(t.size() == 3);
  CHECK(t[0].name == "platform");
  CHECK(t[0].line == 5);
  CHECK(t[1].name == "link");
  CHECK(t[1].line == 6);
  CHECK(t[1].attr("id") == "l1");
  CHECK(t[1].attr("latency") == "1ms");
  CHECK(t[1].attr("missing").empty());
  CHECK(t[2].name == "host");
  CHECK(t[2].line == 8);
  CHECK(t[2].attr("id") == "a b");
}
