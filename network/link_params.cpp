#include "network/link_params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "engine/rng.hpp"

namespace fedrl {

bool Outage::covers(int i, bool up) const {
  switch (target) {
    case Target::kServer:
      return true;
    case Target::kAgent:
      return agent == i;
    case Target::kUplink:
      return up && agent == i;
    case Target::kDownlink:
      return !up && agent == i;
  }
  return false;
}

std::optional<Outage> parse_outage(const std::string& text) {
  const std::string s = strip(text);
  const auto at = s.find('@');
  if (at == std::string::npos) return std::nullopt;
  const std::string who = s.substr(0, at), when = s.substr(at + 1);
  Outage o;
  if (who == "server") {
    o.target = Outage::Target::kServer;
  } else {
    const auto colon = who.find(':');
    if (colon == std::string::npos) return std::nullopt;
    const std::string kind = who.substr(0, colon);
    if (kind == "agent")
      o.target = Outage::Target::kAgent;
    else if (kind == "uplink")
      o.target = Outage::Target::kUplink;
    else if (kind == "downlink")
      o.target = Outage::Target::kDownlink;
    else
      return std::nullopt;
    auto id = parse_number(who.substr(colon + 1));
    if (!id || *id < 0 || *id != std::floor(*id) || *id > 1e9) return std::nullopt;
    o.agent = static_cast<int>(*id);
  }
  // The dash separating A and B: the first '-' after a digit or '.' (A is non-negative).
  std::size_t dash = std::string::npos;
  for (std::size_t k = 1; k < when.size(); ++k)
    if (when[k] == '-' && when[k - 1] != 'e' && when[k - 1] != 'E') {
      dash = k;
      break;
    }
  if (dash == std::string::npos) return std::nullopt;
  auto a = parse_number(when.substr(0, dash)), b = parse_number(when.substr(dash + 1));
  if (!a || !b || *a < 0 || !(*a < *b)) return std::nullopt;
  const auto begin = seconds_to_time(*a), end = seconds_to_time(*b);
  if (!begin || !end || !(*begin < *end)) return std::nullopt;  // beyond the clock, or < 1 ns
  o.begin = *begin;
  o.end = *end;
  return o;
}

}  // namespace fedrl

namespace fedrl {

LinkDraw draw_link(const Dist& latency, const Dist& bandwidth, std::uint64_t seed, int agent,
                   bool up) {
  Rng rng =
      Rng::stream(seed, static_cast<std::uint64_t>(agent), up ? "net.link.up" : "net.link.down");
  LinkDraw d;
  d.latency = latency.draw(rng);
  d.bandwidth = bandwidth.draw(rng);
  return d;
}

std::optional<Time> outage_overlap(const std::vector<Outage>& outages, int agent, bool up,
                                   Time from, Time to) {
  std::optional<Time> end;
  for (const Outage& o : outages)
    if (o.covers(agent, up) && o.begin <= to && from < o.end && (!end || o.end > *end)) end = o.end;
  return end;
}

}  // namespace fedrl
