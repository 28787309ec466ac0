// Device capacity and availability traces (timing.device_trace, network.availability_trace):
// plain-text CSV files with a header line, one row per client (device) or per offline window
// (availability). Format and meaning: docs/networks.md, "Device and availability traces". A bad
// file throws InputError "FILE:LINE:COLUMN: COLUMN_NAME: expected ..., found ..." (COLUMN counts
// characters from 1).
#pragma once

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

// The agent -> trace client mapping (timing.trace_mapping) over `clients` (trace order):
// by_index (agent i gets client i), seeded_sample (n distinct clients drawn from the stream
// (seed, 0, "trace.mapping")) or n client ids. Throws InputError.
std::vector<std::size_t> map_agents_to_clients(const ParamSet& p,
                                               const std::vector<std::string>& clients, int n,
                                               std::uint64_t seed);

// What the scenario's traces give each agent: its device trace row (the step and update times,
// the link latency and bandwidths), and its offline windows.
struct AgentTraces {
  std::vector<DeviceRow> device;             // per agent (empty: no device trace)
  std::optional<Availability> availability;  // no availability trace: none (always online)
};

// The scenario's traces for n_agents agents. Refuses a trace with a key it overrides, and an
// availability trace with any `network_model` but analytic. Empty if the scenario names none.
AgentTraces load_traces(const ParamSet& p, int n_agents, std::uint64_t seed,
                        const std::string& network_model);

}  // namespace fedrl
