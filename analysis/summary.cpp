#include "analysis/summary.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "analysis/json.hpp"

namespace fedrl {

namespace {
struct JsonParam {
  JsonWriter& w;
  void operator()(bool b) const { w.value(b); }
  void operator()(std::int64_t i) const { w.value(i); }
  void operator()(double d) const { w.value(d); }
  void operator()(const std::string& s) const { w.value(s); }
  template <class T>
  void operator()(const std::vector<T>& l) const {
    w.begin_array();
    for (const auto& x : l) (*this)(x);
    w.end_array();
  }
};
void param_value(JsonWriter& w, const ParamValue& v) { std::visit(JsonParam{w}, v); }

void optional_value(JsonWriter& w, const std::optional<double>& v) {
  if (v)
    w.value(*v);
  else
    w.null();
}
}  // namespace

std::string config_json(const ParamSet& p) {
  // Group keys by section, keeping each section's keys sorted.
  std::map<std::string, std::map<std::string, ParamValue>> sections;
  for (const auto& [k, v] : p.values()) {
    const auto dot = k.find('.');
    sections[k.substr(0, dot)][k.substr(dot + 1)] = v;
  }
  JsonWriter w;
  w.begin_object();
  for (const auto& [sec, keys] : sections) {
    w.key(sec).begin_object();
    for (const auto& [k, v] : keys) {
      w.key(k);
      param_value(w, v);
    }
    w.end_object();
  }
  w.end_object();
  std::string out = w.str();
  while (!out.empty() && out.back() == '\n') out.pop_back();
  return out;
}

std::string summary_json(const Scenario& s, const RunResult& r) {
  JsonWriter w;
  w.begin_object();
  w.key("fedrl_version").value("0.1.0");
  w.key("scenario").value(s.params.file());
  w.key("name").value(s.name);
  w.key("seed").value(static_cast<std::uint64_t>(s.seed));
  w.key("config");
  // Re-indent the nested config under this key.
  std::string cfg = config_json(s.params);
  std::string indented;
  for (char c : cfg) {
    indented += c;
    if (c == '\n') indented += "  ";
  }
  w.raw(indented);
  w.key("win_ratio").value(r.win_ratio);
  w.key("train_win_ratio").value(r.train_win_ratio);
  w.key("baseline_win_ratio");
  optional_value(w, r.baseline_win_ratio);
  w.key("p_sa");
  optional_value(w, r.p_sa);
  if (s.env_kind == "autonav") {
    w.key("mean_safe_flight");
    optional_value(w, r.mean_safe_flight);
    w.key("baseline_mean_safe_flight");
    optional_value(w, r.baseline_mean_safe_flight);
  }
  w.key("consensus_std").value(r.consensus_std);
  w.key("consensus_norm").value(r.consensus_norm);
  w.key("agents").begin_array();
  for (const auto& a : r.agents) {
    w.begin_object();
    w.key("id").value(a.id);
    w.key("role").value(a.role);
    w.key("environment").value(a.environment);
    w.key("win_ratio").value(a.win_ratio);
    w.key("train_win_ratio").value(a.train_win_ratio);
    w.key("eval_return").value(a.eval_return);
    if (a.mean_safe_flight) w.key("mean_safe_flight").value(*a.mean_safe_flight);
    w.key("messages_sent").value(a.messages_sent);
    w.key("bytes_sent").value(a.bytes_sent);
    w.key("bytes_received").value(a.bytes_received);
    w.end_object();
  }
  w.end_array();
  w.key("rounds").value(static_cast<std::uint64_t>(r.rounds.size()));
  w.key("sim_time_seconds").value(r.sim_time_seconds);
  w.key("wall_seconds").value(r.wall_seconds);
  w.key("events").value(r.events);
  w.key("messages").value(r.messages);
  w.key("bytes").value(r.bytes);
  w.key("retransmissions").value(r.retransmissions);
  w.key("lost_messages").value(r.lost);
  w.key("fingerprint").value(r.fingerprint);
  w.key("params_fingerprint").value(r.params_fingerprint);
  w.end_object();
  return w.str();
}

std::string episodes_csv(const Scenario&, const RunResult& r) {
  std::string out = "episode,agent,return,steps,win,progress,sim_time\n";
  char buf[160];
  for (const auto& e : r.episodes) {
    std::snprintf(buf, sizeof buf, "%d,%d,%s,%d,%d,%s,%s\n", e.episode, e.agent,
                  json_number(e.total_reward).c_str(), e.steps, e.win ? 1 : 0,
                  json_number(e.progress).c_str(), json_number(to_seconds(e.sim_time)).c_str());
    out += buf;
  }
  return out;
}

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error(path + ": cannot write");
    f << content;
    f.flush();
    if (!f) throw std::runtime_error(path + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path + ": cannot rename into place: " + ec.message());
}

void write_outputs(const std::string& dir, const Scenario& s, const RunResult& r) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the output directory: " + ec.message());
  // episodes.csv first: summary.json's presence marks a complete run.
  write_file_atomic(dir + "/episodes.csv", episodes_csv(s, r));
  if (!r.trajectories_svg.empty()) write_file_atomic(dir + "/trajectories.svg", r.trajectories_svg);
  write_file_atomic(dir + "/summary.json", summary_json(s, r));
}

}  // namespace fedrl
