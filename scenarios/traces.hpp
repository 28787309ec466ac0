// Device capacity and availability traces (timing.device_trace, network.availability_trace):
// plain-text CSV files with a header line, one row per client (device) or per offline window
// (availability). Format and meaning: docs/networks.md, "Device and availability traces". A bad
// file throws InputError "FILE:LINE:COLUMN: COLUMN_NAME: expected ..., found ..." (COLUMN counts
// characters from 1).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "engine/time.hpp"
#include "network/availability.hpp"

namespace fedrl {

class ParamSet;

struct DeviceRow {
  std::string client;
  double step_time = 0, update_time = 0;  // s
  double upload = 0, download = 0;        // bytes/s
  double latency = 0;                     // s
  int line = 0;                           // where it is in its file
  // The column (from 1) of each field, in the header's order: client_id, step_time_s,
  // update_time_s, upload_bytes_per_s, download_bytes_per_s, latency_s.
  std::array<int, 6> column{};
};

struct DeviceTrace {
  std::vector<DeviceRow> rows;  // file order
  std::unordered_map<std::string, std::size_t> index;
};

struct OfflineWindow {
  Time from = 0, to = 0;
  int line = 0;
};

struct AvailabilityTrace {
  std::vector<std::string> clients;  // order of first appearance
  // per client (clients' order): its windows, sorted and disjoint
  std::vector<std::vector<OfflineWindow>> windows;
  std::unordered_map<std::string, std::size_t> index;
  std::vector<int> first_line;  // per client: the line of its first window
};

// Throws InputError for an unreadable file or a bad row.
DeviceTrace load_device_trace(const std::string& path);
// `period` (s, 0: windows happen once): each window must end by it, and no client may be offline
// for a whole period.
AvailabilityTrace load_availability_trace(const std::string& path, double period);
// The same, read once per version of the file in a process (file_digest) and shared: every run
// and check of a sweep over one trace parses it once.
std::shared_ptr<const DeviceTrace> cached_device_trace(const std::string& path);
std::shared_ptr<const AvailabilityTrace> cached_availability_trace(const std::string& path,
                                                                   double period);

// The agent -> trace client mapping (timing.trace_mapping) over `clients` (trace order):
// by_index (agent i gets client i), seeded_sample (n distinct clients drawn from the stream
// (seed, 0, "trace.mapping")) or n client ids. Throws InputError.
std::vector<std::size_t> map_agents_to_clients(const ParamSet& p,
                                               const std::vector<std::string>& clients, int n,
                                               std::uint64_t seed);

// What the scenario's traces give each agent: its device trace row (the step and update times,
// the link latency and bandwidths), and its offline windows.
struct AgentTraces {
  std::vector<DeviceRow> device;               // per agent (empty: no device trace)
  std::optional<Availability> availability;    // no availability trace: none (always online)
  std::string device_path, availability_path;  // resolved
  // Per agent with an availability trace: its client, and the line of the client's first window
  // (0: a client without windows).
  std::vector<std::string> client;
  std::vector<int> client_line;
};

// The scenario's traces for n_agents agents. Refuses a trace with a key it overrides, and an
// availability trace with any `network_model` but analytic. Empty if the scenario names none.
AgentTraces load_traces(const ParamSet& p, int n_agents, std::uint64_t seed,
                        const std::string& network_model);

// "SCENARIO:LINE: timing.device_trace: TRACE:LINE:COLUMN: FIELD: expected ..., found ..." for
// field f (DeviceRow::column's order) of agent i's device row.
[[noreturn]] void fail_device_field(const ParamSet& p, const AgentTraces& t, int agent,
                                    std::size_t f, const std::string& expected,
                                    const std::string& found);

// Refuses what a trace gives an agent that cannot work, blaming the trace's file, line and
// column: a device row whose link cannot carry the largest message (`max_bytes`) within the
// clock's range, whose episode (`max_steps` steps) or whose `episodes` episodes one after another
// pass it; and, under a periodic availability trace, an agent none of whose online stretches is
// long enough for the largest message to cross its links (latency + bytes / bandwidth, as drawn
// for the run): the transport would resend it for ever (docs/networks.md).
struct NetworkSpec;
void check_traces(const ParamSet& p, const AgentTraces& t, const NetworkSpec& net,
                  std::uint64_t seed, std::uint64_t max_bytes, int max_steps, int episodes);

}  // namespace fedrl
