// Helpers shared by the network tests (network_test.cpp, simgrid_test.cpp).
#pragma once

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
#include "network/platform_scan.hpp"
#include "network/simgrid_module.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"
#include "test_util.hpp"

namespace fedrl::nettest {

// The simgrid model is loaded as fedrl loads it: dlopen of the module, here named by the
// environment variable (the test binary does not sit next to it).
inline const bool g_module_named = setenv(kSimgridModuleEnv, FEDRL_SIMGRID_MODULE_PATH, 0) == 0;

// The SimGrid cases run twice (SIMGRID_BOTH_PATHS): comms started from the maestro, and every
// comm a transfer between two actors (the path beyond 1000 comms in flight). Same expected times.
inline int g_direct_comms = 1000;
#define SIMGRID_BOTH_PATHS()                          \
  SUBCASE("maestro comms") { g_direct_comms = 1000; } \
  SUBCASE("actor transfers") { g_direct_comms = 0; }

inline NetworkSpec spec_for(int n, const std::string& model, const std::string& latency,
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
inline Outcome run_messages(NetworkModel& net, const std::vector<Message>& msgs,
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

inline Message msg(int src, int dst, std::uint64_t bytes) {
  Message m;
  m.src = src;
  m.dst = dst;
  m.wire_bytes = bytes;
  return m;
}

// Runs `fn` in a forked child and returns what it printed (its return value); the child must
// exit normally.
inline std::string in_child(const std::function<std::string()>& fn) {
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

inline std::string times(const std::vector<Time>& v) {
  std::string s;
  for (Time t : v) s += std::to_string(t) + " ";
  return s;
}

}  // namespace fedrl::nettest
