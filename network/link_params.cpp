#include "network/link_params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "engine/rng.hpp"

namespace fedrl {

namespace {
// A finite number spanning all of `s` (no surrounding text).
std::optional<double> parse_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string strip(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

// "name(x,y,...)" -> the numbers; nullopt if malformed or `name` differs.
std::optional<std::vector<double>> call_args(const std::string& s, const std::string& name) {
  if (s.size() < name.size() + 2 || s.compare(0, name.size(), name) != 0) return std::nullopt;
  if (s[name.size()] != '(' || s.back() != ')') return std::nullopt;
  const std::string inner = s.substr(name.size() + 1, s.size() - name.size() - 2);
  std::vector<double> out;
  std::size_t pos = 0;
  for (;;) {
    const auto comma = inner.find(',', pos);
    auto v = parse_number(strip(inner.substr(pos, comma - pos)));
    if (!v) return std::nullopt;
    out.push_back(*v);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}
}  // namespace

double Dist::draw(Rng& rng) const {
  switch (kind) {
    case Kind::kConst:
      return a;
    case Kind::kUniform:
      return rng.uniform(a, b);
    case Kind::kNormal:
      return std::max(0.0, rng.normal(a, b));
    case Kind::kLogNormal:
      return std::exp(rng.normal(a, b));
    case Kind::kExp:
      return rng.exponential(a);
  }
  return a;
}

double Dist::min_value() const {
  switch (kind) {
    case Kind::kConst:
    case Kind::kUniform:
      return a;
    case Kind::kNormal:
      return std::max(0.0, a - b * Rng::normal_max());
    case Kind::kLogNormal:
      return std::exp(a - b * Rng::normal_max());
    case Kind::kExp:
      return 0.0;
  }
  return a;
}

double Dist::max_value() const {
  switch (kind) {
    case Kind::kConst:
      return a;
    case Kind::kUniform:
      return b;
    case Kind::kNormal:
      return std::max(0.0, a + b * Rng::normal_max());
    case Kind::kLogNormal:
      return std::exp(a + b * Rng::normal_max());
    case Kind::kExp:
      return a * Rng::exponential_max();
  }
  return a;
}

std::optional<Dist> parse_dist(const std::string& text) {
  const std::string s = strip(text);
  Dist d;
  if (auto v = parse_number(s)) {
    if (*v < 0) return std::nullopt;
    d.a = *v;
    return d;
  }
  struct Form {
    const char* name;
    Dist::Kind kind;
    std::size_t arity;
  };
  static const Form forms[] = {{"uniform", Dist::Kind::kUniform, 2},
                               {"normal", Dist::Kind::kNormal, 2},
                               {"lognormal", Dist::Kind::kLogNormal, 2},
                               {"exp", Dist::Kind::kExp, 1}};
  for (const Form& f : forms) {
    auto args = call_args(s, f.name);
    if (!args || args->size() != f.arity) continue;
    d.kind = f.kind;
    d.a = (*args)[0];
    d.b = f.arity > 1 ? (*args)[1] : 0.0;
    if (d.kind == Dist::Kind::kUniform && !(0 <= d.a && d.a <= d.b)) return std::nullopt;
    if ((d.kind == Dist::Kind::kNormal || d.kind == Dist::Kind::kLogNormal) && d.b < 0)
      return std::nullopt;
    if (d.kind == Dist::Kind::kExp && !(d.a > 0)) return std::nullopt;
    return d;
  }
  return std::nullopt;
}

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
