// Link parameter syntax shared by the analytic and simgrid models: a value that is either a
// constant or a distribution drawn once per link (engine/distribution.hpp), and outage windows.
//
//   Outage: "agent:I@A-B" | "uplink:I@A-B" | "downlink:I@A-B" | "server@A-B"
//           (A, B in seconds of simulated time, 0 <= A < B <= kClockMaxSeconds; the window is
//           [A, B))
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/distribution.hpp"
#include "engine/time.hpp"

namespace fedrl {

class Rng;

struct Outage {
  enum class Target { kAgent, kUplink, kDownlink, kServer };
  Target target = Target::kAgent;
  int agent = -1;  // -1 for kServer
  Time begin = 0, end = 0;
  // True if the window covers agent i's uplink (up) or downlink (!up).
  bool covers(int i, bool up) const;
};

// Parses the Outage syntax above; nullopt if `text` is not in it.
std::optional<Outage> parse_outage(const std::string& text);

}  // namespace fedrl

namespace fedrl {

// One access link's parameters, drawn once per link.
struct LinkDraw {
  double latency = 0.0;    // s
  double bandwidth = 0.0;  // bytes/s
};

// Agent i's uplink (up) or downlink: latency then bandwidth drawn from the stream
// (seed, i, "net.link.up" | "net.link.down"), so adding an agent changes no other link.
LinkDraw draw_link(const Dist& latency, const Dist& bandwidth, std::uint64_t seed, int agent,
                   bool up);

// The end of the last outage window covering agent i's up/down link that overlaps the interval
// [from, to] (a message sent or in flight during it), or nullopt if none does.
std::optional<Time> outage_overlap(const std::vector<Outage>& outages, int agent, bool up,
                                   Time from, Time to);

}  // namespace fedrl
