#include "scenarios/traces.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <numeric>

#include "engine/csv.hpp"
#include "engine/files.hpp"
#include "engine/input_error.hpp"
#include "engine/params.hpp"
#include "engine/rng.hpp"
#include "network/link_params.hpp"
#include "network/network_spec.hpp"
#include "scenarios/memory.hpp"

namespace fedrl {

namespace {

void check_client_id(const CsvTable& csv, const std::vector<CsvField>& row) {
  const std::string& t = row[0].text;
  const bool ok = !t.empty() && std::all_of(t.begin(), t.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.' ||
           ch == ':';
  });
  if (!ok) csv.fail(row, 0, "a client id of letters, digits and _ - . :", shown(t));
}

// A parsed trace takes about this many bytes of memory per byte of its file (a row of some 25
// characters becomes a window, its sorting copy and each agent's copy).
constexpr double kTraceBytesPerByte = 4;

// A number's text as a message shows it: as written, unless it is long.
std::string as_found(const std::string& t) { return t.size() <= 40 ? t : shown(t); }

// A time of the trace: a number in [0, the clock's range].
Time trace_time(const CsvTable& csv, const std::vector<CsvField>& row, std::size_t c) {
  const double v = csv.number(row, c);
  if (!(v >= 0 && v <= kClockMaxSeconds))
    csv.fail(row, c, fmt::format("a time in [0, {}] s (the clock's range)", kClockMaxSeconds),
             as_found(row[c].text));
  return from_seconds(v);
}

// A time in s as read (15 s, not 15.000000000000002 as to_seconds would print it).
double seconds(Time t) { return static_cast<double>(t) / 1e9; }

// Runs `f`, prefixing an InputError with the scenario key's location.
template <class F>
auto under_key(const ParamSet& p, const std::string& key, F f) {
  try {
    return f();
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}: {}", p.location(key), key, e.what()));
  }
}

}  // namespace

DeviceTrace load_device_trace(const std::string& path) {
  CsvTable csv(path, "a trace file",
               {"client_id", "step_time_s", "update_time_s", "upload_bytes_per_s",
                "download_bytes_per_s", "latency_s"});
  DeviceTrace t;
  std::vector<CsvField> row;
  std::vector<int> lines;
  while (csv.next(row)) {
    check_client_id(csv, row);
    DeviceRow d;
    d.client = row[0].text;
    for (std::size_t c : {1, 2, 5}) {
      const double v = csv.number(row, c);
      if (!(v >= 0 && v <= kClockMaxSeconds))
        csv.fail(row, c, fmt::format("a duration in [0, {}] s", kClockMaxSeconds),
                 as_found(row[c].text));
      (c == 1 ? d.step_time : c == 2 ? d.update_time : d.latency) = v;
    }
    for (std::size_t c : {3, 4}) {
      const double v = csv.number(row, c);
      if (!(v > 0)) csv.fail(row, c, "a bandwidth > 0 (bytes/s)", as_found(row[c].text));
      (c == 3 ? d.upload : d.download) = v;
    }
    d.line = csv.line();
    for (std::size_t c = 0; c < d.column.size(); ++c) d.column[c] = row[c].column;
    const auto [it, fresh] = t.index.emplace(d.client, t.rows.size());
    if (!fresh)
      csv.fail(row, 0, "one row per client",
               fmt::format("\"{}\" again (first at line {})", d.client, lines[it->second]));
    t.rows.push_back(std::move(d));
    lines.push_back(csv.line());
  }
  return t;
}

AvailabilityTrace load_availability_trace(const std::string& path, double period) {
  CsvTable csv(path, "a trace file", {"client_id", "offline_from_s", "offline_to_s"});
  const Time P = from_seconds(period);
  AvailabilityTrace t;
  std::vector<CsvField> row;
  std::vector<std::vector<std::pair<OfflineWindow, int>>> cols;  // window, its from column
  while (csv.next(row)) {
    check_client_id(csv, row);
    const Time from = trace_time(csv, row, 1), to = trace_time(csv, row, 2);
    if (!(to > from)) {
      // Times are whole nanoseconds: a window shorter than half of one is no window at all.
      if (csv.number(row, 2) > csv.number(row, 1))
        csv.fail(row, 2,
                 fmt::format("a window of at least 1 ns (times are rounded to whole nanoseconds)"),
                 fmt::format("[{}, {}) s, which rounds to [{}, {}) ns", as_found(row[1].text),
                             as_found(row[2].text), from, to));
      csv.fail(row, 2, fmt::format("a time > offline_from_s ({})", as_found(row[1].text)),
               as_found(row[2].text));
    }
    if (P > 0 && to > P)
      csv.fail(row, 2,
               fmt::format("a time <= network.availability_period ({} s: windows repeat with it)",
                           period),
               as_found(row[2].text));
    const auto [it, fresh] = t.index.emplace(row[0].text, t.clients.size());
    if (fresh) {
      t.clients.push_back(row[0].text);
      t.first_line.push_back(csv.line());
      cols.emplace_back();
    }
    cols[it->second].push_back({OfflineWindow{from, to, csv.line()}, row[1].column});
  }
  for (std::size_t c = 0; c < cols.size(); ++c) {
    auto& w = cols[c];
    std::stable_sort(w.begin(), w.end(),
                     [](const auto& a, const auto& b) { return a.first.from < b.first.from; });
    Time online = 0;  // online time in a period
    for (std::size_t j = 0; j < w.size(); ++j) {
      if (j > 0 && w[j].first.from < w[j - 1].first.to) {
        const auto& [a, b] = std::minmax(w[j - 1], w[j], [](const auto& x, const auto& y) {
          return x.first.line < y.first.line;
        });
        throw InputError(fmt::format(
            "{}:{}:{}: offline_from_s: expected windows of one client that do not overlap, found "
            "[{}, {}) s of \"{}\", which overlaps [{}, {}) s of line {}",
            path, b.first.line, b.second, seconds(b.first.from), seconds(b.first.to), t.clients[c],
            seconds(a.first.from), seconds(a.first.to), a.first.line));
      }
      online += w[j].first.from - (j > 0 ? w[j - 1].first.to : 0);
    }
    if (P > 0 && online + (P - w.back().first.to) == 0)
      throw InputError(
          fmt::format("{}:{}:1: client_id: expected a client online for some of every period "
                      "(network.availability_period = {} s), found \"{}\" offline for all of it",
                      path, t.first_line[c], period, t.clients[c]));
    t.windows.emplace_back();
    for (const auto& x : w) t.windows.back().push_back(x.first);
  }
  return t;
}

namespace {
// Parsed traces, per path and version of the file (and period): a sweep's runs share one parse.
template <class T, class Load>
std::shared_ptr<const T> cached(const std::string& path, double period, Load load) {
  static std::mutex mu;
  static std::map<std::pair<std::string, double>, std::pair<std::string, std::shared_ptr<const T>>>
      cache;
  const std::string version = file_digest(path);
  const auto key = std::make_pair(path, period);
  {
    std::lock_guard<std::mutex> lock(mu);
    const auto it = cache.find(key);
    if (!version.empty() && it != cache.end() && it->second.first == version)
      return it->second.second;
  }
  auto t = std::make_shared<const T>(load());
  if (version.empty()) return t;
  std::lock_guard<std::mutex> lock(mu);
  cache[key] = {version, t};
  return t;
}
}  // namespace

std::shared_ptr<const DeviceTrace> cached_device_trace(const std::string& path) {
  return cached<DeviceTrace>(path, 0.0, [&] { return load_device_trace(path); });
}

std::shared_ptr<const AvailabilityTrace> cached_availability_trace(const std::string& path,
                                                                   double period) {
  return cached<AvailabilityTrace>(path, period,
                                   [&] { return load_availability_trace(path, period); });
}

std::vector<std::size_t> map_agents_to_clients(const ParamSet& p,
                                               const std::vector<std::string>& clients, int n,
                                               std::uint64_t seed) {
  const std::string key = "timing.trace_mapping";
  const auto& m = p.get_string_list(key);
  const auto count = static_cast<std::size_t>(n);
  std::vector<std::size_t> out;
  if (m.size() == 1 && (m[0] == "by_index" || m[0] == "seeded_sample")) {
    if (clients.size() < count)
      p.fail(key,
             fmt::format("a trace of at least federation.n_agents = {} clients for \"{}\", or a "
                         "list of {} client ids",
                         n, m[0], n),
             fmt::format("{} clients", clients.size()));
    out.resize(clients.size());
    std::iota(out.begin(), out.end(), std::size_t{0});
    if (m[0] == "seeded_sample") {  // a partial Fisher-Yates shuffle
      Rng rng = Rng::stream(seed, 0, "trace.mapping");
      for (std::size_t j = 0; j < count; ++j)
        std::swap(out[j], out[j + rng.uniform_int(out.size() - j)]);
    }
    out.resize(count);
    return out;
  }
  if (m.size() != count)
    p.fail(key, fmt::format("\"by_index\", \"seeded_sample\" or {} client ids (one per agent)", n),
           fmt::format("{} values", m.size()));
  std::unordered_map<std::string, std::size_t> index;
  for (std::size_t j = 0; j < clients.size(); ++j) index.emplace(clients[j], j);
  for (const std::string& id : m) {
    const auto it = index.find(id);
    if (it == index.end())
      p.fail(key, "client ids of the trace", fmt::format("\"{}\", which it does not list", id));
    out.push_back(it->second);
  }
  return out;
}

AgentTraces load_traces(const ParamSet& p, int n_agents, std::uint64_t seed,
                        const std::string& network_model) {
  const std::string& device = p.get_string("timing.device_trace");
  const std::string& avail = p.get_string("network.availability_trace");
  const double period = p.get_double("network.availability_period");
  // A period repeats the availability trace's windows: without one it would be ignored.
  if (avail.empty() && period > 0)
    p.fail("network.availability_period", "0 without network.availability_trace",
           fmt::format("{}", period));
  if (device.empty() && avail.empty()) {
    if (p.is_set("timing.trace_mapping"))
      p.fail("timing.trace_mapping",
             "no mapping without timing.device_trace or network.availability_trace",
             to_toml(p.value("timing.trace_mapping")));
    return {};
  }
  const std::size_t n = static_cast<std::size_t>(n_agents);
  if (!device.empty())
    for (const char* k :
         {"timing.step_time", "timing.update_time", "network.latency", "network.bandwidth"})
      if (p.is_set(k))
        p.fail(k,
               fmt::format("no value with timing.device_trace (the trace gives every agent's "
                           "step_time_s, update_time_s, upload_bytes_per_s, "
                           "download_bytes_per_s and latency_s)"),
               to_toml(p.value(k)));
  if (!avail.empty() && network_model != "analytic")
    p.fail("network.availability_trace",
           "no trace with network.model = \"" + network_model +
               "\" (availability traces need \"analytic\": ideal has no links, simgrid does not "
               "take them yet)",
           "\"" + avail + "\"");
  // Each trace's memory is checked before it is read (a parsed row takes a few times its text).
  AgentTraces out;
  for (const auto& [key, path] :
       {std::make_pair(std::string("timing.device_trace"), device),
        std::make_pair(std::string("network.availability_trace"), avail)}) {
    if (path.empty()) continue;
    std::error_code ec;
    const auto size = std::filesystem::file_size(p.resolve_path(path), ec);
    if (ec) continue;  // reading it names the problem
    MemoryEstimate e;
    e.parts.push_back({fmt::format("the trace {} ({} bytes x {} once parsed)", p.resolve_path(path),
                                   size, kTraceBytesPerByte),
                       kTraceBytesPerByte * static_cast<double>(size), key});
    check_memory(p, e, "a trace");
  }
  static const DeviceTrace no_device;
  static const AvailabilityTrace no_availability;
  std::shared_ptr<const DeviceTrace> dp;
  std::shared_ptr<const AvailabilityTrace> ap;
  if (!device.empty()) {
    out.device_path = p.resolve_path(device);
    dp = under_key(p, "timing.device_trace", [&] { return cached_device_trace(out.device_path); });
  }
  if (!avail.empty()) {
    out.availability_path = p.resolve_path(avail);
    ap = under_key(p, "network.availability_trace",
                   [&] { return cached_availability_trace(out.availability_path, period); });
  }
  const DeviceTrace& dt = dp ? *dp : no_device;
  const AvailabilityTrace& at = ap ? *ap : no_availability;
  // The clients: the device trace's; without one, the availability trace's.
  std::vector<std::string> clients;
  if (!device.empty()) {
    for (const DeviceRow& r : dt.rows) clients.push_back(r.client);
    for (std::size_t c = 0; c < at.clients.size(); ++c)
      if (dt.index.count(at.clients[c]) == 0)
        throw InputError(
            fmt::format("{}: network.availability_trace: {}:{}:1: client_id: expected a client of "
                        "timing.device_trace ({}), found \"{}\"",
                        p.location("network.availability_trace"), p.resolve_path(avail),
                        at.first_line[c], p.resolve_path(device), at.clients[c]));
  } else {
    clients = at.clients;
  }
  const std::vector<std::size_t> map = map_agents_to_clients(p, clients, n_agents, seed);
  if (!device.empty())
    for (std::size_t i = 0; i < n; ++i) out.device.push_back(dt.rows[map[i]]);
  if (!avail.empty()) {
    out.availability.emplace();
    Availability& a = *out.availability;
    a.period = from_seconds(period);
    a.offline.assign(n, {});
    out.client.assign(n, "");
    out.client_line.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      out.client[i] = clients[map[i]];
      const auto it = at.index.find(clients[map[i]]);
      if (it == at.index.end()) continue;  // always online
      out.client_line[i] = at.first_line[it->second];
      for (const OfflineWindow& w : at.windows[it->second]) {
        a.offline[i].emplace_back(w.from, w.to);
      }
    }
  }
  return out;
}

void fail_device_field(const ParamSet& p, const AgentTraces& t, int agent, std::size_t f,
                       const std::string& expected, const std::string& found) {
  static const char* names[] = {"client_id",          "step_time_s",          "update_time_s",
                                "upload_bytes_per_s", "download_bytes_per_s", "latency_s"};
  const DeviceRow& r = t.device[static_cast<std::size_t>(agent)];
  throw InputError(fmt::format("{}: timing.device_trace: {}:{}:{}: {}: expected {}, found {}",
                               p.location("timing.device_trace"), t.device_path, r.line,
                               r.column[f], names[f], expected, found));
}

void check_traces(const ParamSet& p, const AgentTraces& t, const NetworkSpec& net,
                  std::uint64_t seed, std::uint64_t max_bytes, int max_steps, int episodes) {
  const double bytes = static_cast<double>(max_bytes);
  const std::string clock = fmt::format("the clock's range ({} s)", kClockMaxSeconds);
  for (std::size_t i = 0; i < t.device.size(); ++i) {
    const DeviceRow& r = t.device[i];
    const int agent = static_cast<int>(i);
    // The links: the largest message on the slower of them, at the row's values.
    const bool up = r.upload <= r.download;
    const double cross = r.latency + bytes / std::min(r.upload, r.download);
    if (net.model != "ideal" && !(cross <= kClockMaxSeconds))
      fail_device_field(
          p, t, agent, up ? 3 : 4,
          fmt::format("links on which the largest message ({} bytes) crosses within "
                      "{} (latency_s + bytes / bandwidth)",
                      max_bytes, clock),
          fmt::format("{:g} ({:.3g} s on agent {}'s {}link, client \"{}\")",
                      up ? r.upload : r.download, cross, i, up ? "up" : "down", r.client));
    // An episode, and the agent's episodes one after another (its own time alone).
    const double episode = max_steps * r.step_time + r.update_time;
    if (!(episode <= kClockMaxSeconds))
      fail_device_field(p, t, agent, 1,
                        "an episode (env.max_steps x step_time_s + update_time_s) within " + clock,
                        fmt::format("{} x {:g} s + {:g} s for agent {} (client \"{}\")", max_steps,
                                    r.step_time, r.update_time, i, r.client));
    if (!(episodes * episode <= kClockMaxSeconds))
      fail_device_field(
          p, t, agent, 1,
          "episodes whose run fits " + clock +
              " (run.episodes x (env.max_steps x step_time_s + "
              "update_time_s))",
          fmt::format("{} x ({} x {:g} s + {:g} s) = {:.3g} s for agent {} (client \"{}\")",
                      episodes, max_steps, r.step_time, r.update_time, episodes * episode, i,
                      r.client));
  }
  if (!t.availability || t.availability->period <= 0 || net.model != "analytic") return;
  const Availability& a = *t.availability;
  for (std::size_t i = 0; i < a.offline.size(); ++i) {
    const auto& w = a.offline[i];
    if (w.empty()) continue;  // always online
    // Its longest online stretch in a period (the one across the period's end included).
    Time online = w.front().first + (a.period - w.back().second), from = w.back().second;
    for (std::size_t j = 1; j < w.size(); ++j)
      if (w[j].first - w[j - 1].second > online) {
        online = w[j].first - w[j - 1].second;
        from = w[j - 1].second;
      }
    // A message crosses a link in one attempt of latency + bytes / bandwidth (plus a jitter that
    // can be 0), as the link is drawn for the run; it must arrive before the agent goes offline.
    for (bool up : {true, false}) {
      const int agent = static_cast<int>(i);
      const LinkDraw l = draw_link(net.latency[i], net.link_bandwidth(agent, up), seed, agent, up);
      const Time need = from_seconds(l.latency + bytes / l.bandwidth);
      if (need < online) continue;
      throw InputError(fmt::format(
          "{}: network.availability_trace: {}:{}:1: client_id: expected a client online long "
          "enough for the largest message ({} bytes) to cross its links, found \"{}\" online "
          "for at most {} s at a time (from {} s in each period of "
          "network.availability_period = {} s), against {:.6g} s for agent {}'s {}link "
          "(latency {:.6g} s + {} bytes / {:.6g} bytes/s): the message would be resent for ever",
          p.location("network.availability_trace"), t.availability_path, t.client_line[i],
          max_bytes, t.client[i], seconds(online), seconds(from % a.period), seconds(a.period),
          to_seconds(need), i, up ? "up" : "down", l.latency, max_bytes, l.bandwidth));
    }
  }
}

}  // namespace fedrl
