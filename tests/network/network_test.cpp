// Network models: link syntax, exact analytic delivery times, retransmission and loss, outages,
// determinism, the [network] scenario keys and the platform scan (simgrid_test.cpp: SimGrid).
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

TEST_CASE("worst delivery: the analytic link's latency + jitter + bytes / bandwidth; ideal 0") {
  // 10 ms + 4 ms jitter + 250,000 B at 1 MB/s = 264 ms, in both directions; every delivery of
  // such a message, whatever its jitter draw, within it.
  AnalyticNetwork net(spec_for(2, "analytic", "0.01", "1e6", 0.004), 2, 3);
  CHECK(net.worst_delivery(1, true, 250000) == milliseconds(264));
  CHECK(net.worst_delivery(0, false, 250000) == milliseconds(264));
  CHECK(net.worst_delivery(0, true, 0) == milliseconds(14));
  std::vector<Message> msgs;
  for (int i = 0; i < 50; ++i) msgs.push_back(msg(i % 2, kServerNode, 250000));
  const Outcome o = run_messages(net, msgs, std::vector<Time>(msgs.size(), 0));
  Time longest = 0;
  for (Time t : o.delivered) longest = std::max(longest, t);
  CHECK(longest <= milliseconds(264));
  CHECK(longest > milliseconds(262));  // the jitter draws come close to it
  IdealNetwork ideal(2);
  CHECK(ideal.worst_delivery(0, true, 1000000) == 0);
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
