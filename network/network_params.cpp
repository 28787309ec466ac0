// The [network] section of the scenario reference. Syntax of link values and outage windows:
// network/link_params.hpp and network/README.md.
#include "network/network_params.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "engine/params.hpp"

namespace fedrl {

ParamSpecs network_params() {
  ParamSpecs v;
  using T = ParamType;
  using SL = std::vector<std::string>;
  using DL = std::vector<double>;
  v.push_back(make_spec(
      "network.model", T::kString, std::string("ideal"), "",
      "network model: ideal (zero delay), analytic (per-link delays, no sharing), simgrid "
      "(SimGrid flow model with bandwidth sharing)",
      std::nullopt, std::nullopt, {"ideal", "analytic", "simgrid"}));
  v.push_back(make_spec("network.header_bytes", T::kInt, std::int64_t{64}, "bytes",
                        "simulated header size of every message", 0.0));
  v.push_back(make_spec("network.bytes_per_value", T::kInt, std::int64_t{4}, "bytes",
                        "simulated size of one parameter on the wire", 1.0, 8.0));
  v.push_back(make_spec("network.latency", T::kStringList, SL{"0.01"}, "s",
                        "access-link latency per agent (1 or n_agents entries): a number or "
                        "uniform(a,b) | normal(m,sd) | lognormal(mu,sigma) | exp(mean), drawn "
                        "once per link; every draw within the clock's range"));
  v.push_back(make_spec("network.bandwidth", T::kStringList, SL{"1.25e7"}, "bytes/s",
                        "access-link bandwidth per agent (1 or n_agents entries): a positive "
                        "number or uniform(a,b) | normal(m,sd) | lognormal(mu,sigma) whose every "
                        "draw is > 0 (not exp(mean): it draws 0 too)"));
  v.push_back(make_spec("network.jitter", T::kDoubleList, DL{0.0}, "s",
                        "analytic: per-message extra delay uniform in [0, jitter) per agent "
                        "(1 or n_agents entries)",
                        0.0));
  v.push_back(make_spec("network.loss", T::kDoubleList, DL{0.0}, "",
                        "probability that one transmission attempt is lost, per agent (1 or "
                        "n_agents entries); < 1 with the reliable transport; analytic or simgrid",
                        0.0, 1.0));
  v.push_back(make_spec("network.transport", T::kString, std::string("reliable"), "",
                        "reliable: lost or failed attempts are resent after the timeout; lossy: "
                        "they are given up (the receiver never gets them)",
                        std::nullopt, std::nullopt, {"reliable", "lossy"}));
  v.push_back(make_spec("network.retransmit_timeout", T::kDouble, 0.2, "s",
                        "reliable transport: time from an attempt's start to its resend", 0.0,
                        std::nullopt, {}, true));
  v.push_back(make_spec("network.outages", T::kStringList, SL{}, "",
                        "outage windows, each \"agent:I@A-B\", \"uplink:I@A-B\", "
                        "\"downlink:I@A-B\" or \"server@A-B\" (A < B in s of simulated time); "
                        "analytic or simgrid"));
  v.push_back(make_spec("network.availability_trace", T::kString, std::string(""), "",
                        "availability trace (CSV, relative to the scenario): per client offline "
                        "windows, during which the agent neither trains nor sends and its links "
                        "carry nothing; analytic only; empty: none"));
  v.push_back(make_spec("network.availability_period", T::kDouble, 0.0, "s",
                        "the availability trace repeats with this period (every window ends by "
                        "it); 0: it happens once",
                        0.0));
  v.push_back(make_spec("network.server_bandwidth", T::kDouble, 1.25e9, "bytes/s",
                        "simgrid star: bandwidth of the server link every transfer crosses", 0.0,
                        std::nullopt, {}, true));
  v.push_back(make_spec("network.server_latency", T::kDouble, 0.0, "s",
                        "simgrid star: latency of the server link", 0.0));
  v.push_back(make_spec("network.platform", T::kString, std::string(""), "",
                        "simgrid: SimGrid platform XML file (relative to the scenario); empty = "
                        "generate the star"));
  v.push_back(make_spec("network.hosts", T::kStringList, SL{}, "",
                        "simgrid with a platform file: agent i's host name (n_agents entries)"));
  v.push_back(make_spec("network.server_host", T::kString, std::string("server"), "",
                        "simgrid with a platform file: the server's host name"));
  v.push_back(make_spec("network.simgrid_log", T::kBool, false, "",
                        "simgrid: let SimGrid print its warnings (off: critical messages only)"));
  return v;
}

namespace {

// The per-link values of a distribution key. Every value a distribution can draw must be usable
// (Dist::min_value / max_value): a latency (`positive` false) within the clock's range, a
// bandwidth (`positive` true) finite and > 0, so exp(mean), which draws 0 too, is no bandwidth.
std::vector<Dist> dists(const ParamSet& p, const std::string& key, int n, bool positive) {
  std::vector<Dist> out;
  for (const std::string& text :
       per_entity(p, key, p.get_string_list(key), static_cast<std::size_t>(n), "agent")) {
    auto d = parse_dist(text);
    const std::string expected =
        positive ? "a positive number, uniform(a,b) with 0 < a <= b, normal(m,sd) or "
                   "lognormal(mu,sigma) whose every draw is finite and > 0"
                 : fmt::format(
                       "a number >= 0, uniform(a,b) with 0 <= a <= b, normal(m,sd>=0), "
                       "lognormal(mu,sigma>=0) or exp(mean>0), whose every draw fits the clock "
                       "(<= {} s)",
                       kClockMaxSeconds);
    const std::string found = "\"" + text + "\"";
    if (!d) p.fail(key, expected, found);
    if (positive && !(d->min_value() > 0))
      p.fail(key, expected, fmt::format("{} (it can draw {:.3g})", found, d->min_value()));
    if (positive && !std::isfinite(d->max_value()))
      p.fail(key, expected, found + " (it can draw inf)");
    if (!positive && !(d->max_value() <= kClockMaxSeconds))
      p.fail(key, expected, fmt::format("{} (it can draw {:.3g} s)", found, d->max_value()));
    out.push_back(*d);
  }
  return out;
}

// The largest value of a per-agent list.
double largest(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, x);
  return m;
}
}  // namespace

NetworkSpec build_network_spec(const ParamSet& p, int n_agents) {
  NetworkSpec n;
  n.model = p.get_string("network.model");
  n.header_bytes = static_cast<int>(p.get_int("network.header_bytes"));
  n.bytes_per_value = static_cast<int>(p.get_int("network.bytes_per_value"));
  n.latency = dists(p, "network.latency", n_agents, false);
  n.bandwidth = dists(p, "network.bandwidth", n_agents, true);
  n.jitter = per_entity(p, "network.jitter", p.get_double_list("network.jitter"),
                        static_cast<std::size_t>(n_agents), "agent");
  n.loss = per_entity(p, "network.loss", p.get_double_list("network.loss"),
                      static_cast<std::size_t>(n_agents), "agent");
  n.reliable = p.get_string("network.transport") == "reliable";
  n.retransmit_timeout = p.get_double("network.retransmit_timeout");
  if (n.reliable)
    for (double l : n.loss)
      if (l >= 1.0)
        p.fail("network.loss", "values < 1 with network.transport = \"reliable\"",
               fmt::format("{}", l));
  for (const std::string& text : p.get_string_list("network.outages")) {
    auto o = parse_outage(text);
    if (!o)
      p.fail("network.outages",
             fmt::format("windows \"agent:I@A-B\", \"uplink:I@A-B\", \"downlink:I@A-B\" or "
                         "\"server@A-B\" with 0 <= A < B <= {} seconds (the clock's range)",
                         kClockMaxSeconds),
             "\"" + text + "\"");
    if (o->agent >= n_agents)
      p.fail("network.outages", fmt::format("agent indices in [0, {}]", n_agents - 1),
             "\"" + text + "\"");
    n.outages.push_back(*o);
  }
  n.server_bandwidth = p.get_double("network.server_bandwidth");
  n.server_latency = p.get_double("network.server_latency");
  n.server_host = p.get_string("network.server_host");
  n.simgrid_log = p.get_bool("network.simgrid_log");
  const std::string& platform = p.get_string("network.platform");
  if (!platform.empty()) {
    if (n.model != "simgrid")
      p.fail("network.platform", "an empty value unless network.model = \"simgrid\"",
             "\"" + platform + "\" with network.model = \"" + n.model + "\"");
    n.platform = p.resolve_path(platform);
    if (!std::filesystem::is_regular_file(n.platform))
      p.fail("network.platform", "an existing SimGrid platform file", "\"" + n.platform + "\"");
    n.hosts = p.get_string_list("network.hosts");
    if (n.hosts.size() != static_cast<std::size_t>(n_agents))
      p.fail("network.hosts", fmt::format("{} host names (one per agent)", n_agents),
             fmt::format("{} names", n.hosts.size()));
    if (!n.outages.empty())
      p.fail("network.outages",
             "no windows with a platform file (outages are modelled on the generated star only)",
             fmt::format("{} windows", n.outages.size()));
  }
  // Keys that only some models use: refused where they would be silently ignored.
  if (n.model == "ideal" && largest(n.loss) > 0.0)
    p.fail("network.loss",
           "0 with network.model = \"ideal\" (it loses nothing: losses need \"analytic\" or "
           "\"simgrid\")",
           fmt::format("{}", largest(n.loss)));
  if (n.model == "ideal" && !n.outages.empty())
    p.fail("network.outages",
           "no windows with network.model = \"ideal\" (it has no links: outages need "
           "\"analytic\" or \"simgrid\")",
           fmt::format("{} windows", n.outages.size()));
  if (n.model != "analytic" && largest(n.jitter) > 0.0)
    p.fail("network.jitter",
           fmt::format("0 with network.model = \"{}\" (only \"analytic\" models jitter)", n.model),
           fmt::format("{}", largest(n.jitter)));
  // The sync server waits for every update: a transport that gives up on messages cannot be
  // used with it.
  if (!n.reliable && n.model != "ideal" && p.get_string("federation.rounds") == "sync")
    p.fail("network.transport", "\"reliable\" with federation.rounds = \"sync\"", "\"lossy\"");
  return n;
}

void check_transfer_times(const ParamSet& p, const NetworkSpec& n, std::uint64_t max_bytes) {
  if (n.model == "ideal") return;
  const double bytes = static_cast<double>(max_bytes);
  const bool star = n.model == "simgrid" && n.platform.empty();
  for (std::size_t i = 0; i < n.latency.size(); ++i) {
    // The terms of the slowest transfer on agent i's links, each with the key that sets it.
    const std::vector<std::pair<std::string, double>> terms = {
        {"network.latency", n.latency[i].max_value()},
        {"network.jitter", n.jitter[i]},
        {"network.bandwidth",
         bytes / std::min(n.bandwidth[i].min_value(),
                          n.link_bandwidth(static_cast<int>(i), false).min_value())},
        {"network.server_latency", star ? n.server_latency : 0.0},
        {"network.server_bandwidth", star ? bytes / n.server_bandwidth : 0.0}};
    double total = 0.0;
    const std::pair<std::string, double>* worst = &terms.front();
    for (const auto& t : terms) {
      total += t.second;
      if (t.second > worst->second) worst = &t;
    }
    if (total <= kClockMaxSeconds) continue;
    p.fail(
        worst->first,
        fmt::format("links on which the largest message ({} bytes) crosses within the clock's "
                    "range ({} s: latency + jitter + bytes / bandwidth, at the slowest draw)",
                    max_bytes, kClockMaxSeconds),
        fmt::format("{} ({:.3g} s on agent {}'s links)", to_toml(p.value(worst->first)), total, i));
  }
}

}  // namespace fedrl
