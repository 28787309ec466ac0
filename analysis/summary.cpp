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

namespace {
// The first adversary's detection latency (episodes or seconds); "" if none or never flagged.
std::string detection_first(const RunResult& r, bool episodes) {
  if (r.detection_adversaries.empty()) return "";
  const auto& d = r.detection_adversaries.front();
  if (episodes) return d.latency_episodes ? std::to_string(*d.latency_episodes) : "";
  return d.latency_seconds ? json_number(*d.latency_seconds) : "";
}
// 1 if every adversary ends flagged, 0 if not; "" without ComA or adversaries.
std::string detection_all(const RunResult& r) {
  if (!r.coma || r.detection_adversaries.empty()) return "";
  for (const auto& d : r.detection_adversaries)
    if (!d.flagged_from_episode) return "0";
  return "1";
}
// Honest false positives: total flagged episodes, or the number flagged at the end.
std::string honest_flagged(const RunResult& r, bool at_end) {
  if (!r.coma) return "";
  long total = 0;
  for (const auto& h : r.detection_honest)
    total += at_end ? (h.flagged_at_end ? 1 : 0) : h.episodes_flagged;
  return std::to_string(total);
}
}  // namespace

std::vector<std::pair<std::string, std::string>> metric_columns(const RunResult& r) {
  auto opt = [](const std::optional<double>& v) { return v ? json_number(*v) : std::string(); };
  return {{"win_ratio", json_number(r.win_ratio)},
          {"train_win_ratio", json_number(r.train_win_ratio)},
          {"baseline_win_ratio", opt(r.baseline_win_ratio)},
          {"p_sa", opt(r.p_sa)},
          {"consensus_std", json_number(r.consensus_std)},
          {"consensus_norm", json_number(r.consensus_norm)},
          {"mean_safe_flight", opt(r.mean_safe_flight)},
          {"baseline_mean_safe_flight", opt(r.baseline_mean_safe_flight)},
          {"sim_time_seconds", json_number(r.sim_time_seconds)},
          {"mean_round_period_seconds", opt(r.mean_round_period_seconds)},
          {"time_to_target_seconds", opt(r.time_to_target_seconds)},
          {"mean_comm_adversarial", opt(r.mean_comm_adversarial)},
          {"mean_comm_honest", opt(r.mean_comm_honest)},
          {"detection_latency_episodes", detection_first(r, true)},
          {"detection_latency_seconds", detection_first(r, false)},
          {"detection_all_flagged", detection_all(r)},
          {"detection_honest_flagged_episodes", honest_flagged(r, false)},
          {"detection_honest_flagged_at_end", honest_flagged(r, true)},
          {"events", std::to_string(r.events)},
          {"messages", std::to_string(r.messages)},
          {"bytes", std::to_string(r.bytes)},
          {"fingerprint", r.fingerprint},
          {"params_fingerprint", r.params_fingerprint}};
}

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
    w.key("mean_cycle_seconds").value(a.mean_cycle_seconds);
    if (a.cross_eval_reward_pretrain)
      w.key("cross_eval_reward_pretrain").value(*a.cross_eval_reward_pretrain);
    if (a.cross_eval_reward) w.key("cross_eval_reward").value(*a.cross_eval_reward);
    w.key("messages_sent").value(a.messages_sent);
    w.key("bytes_sent").value(a.bytes_sent);
    w.key("bytes_received").value(a.bytes_received);
    w.end_object();
  }
  w.end_array();
  w.key("strategy").value(s.strategy);
  w.key("detection");
  if (!r.coma) {
    w.null();
  } else {
    w.begin_object();
    w.key("adversaries").begin_array();
    for (const auto& d : r.detection_adversaries) {
      w.begin_object();
      w.key("agent").value(d.agent);
      auto opt_int = [&](const std::optional<int>& v) {
        if (v)
          w.value(*v);
        else
          w.null();
      };
      w.key("flagged_from_episode");
      opt_int(d.flagged_from_episode);
      w.key("flagged_from_seconds");
      optional_value(w, d.flagged_from_seconds);
      w.key("latency_episodes");
      opt_int(d.latency_episodes);
      w.key("latency_seconds");
      optional_value(w, d.latency_seconds);
      w.end_object();
    }
    w.end_array();
    w.key("honest").begin_array();
    for (const auto& h : r.detection_honest) {
      w.begin_object();
      w.key("agent").value(h.agent);
      w.key("episodes_flagged").value(h.episodes_flagged);
      w.key("flagged_at_end").value(h.flagged_at_end);
      w.end_object();
    }
    w.end_array();
    w.key("mean_comm_interval_adversarial");
    optional_value(w, r.mean_comm_adversarial);
    w.key("mean_comm_interval_honest");
    optional_value(w, r.mean_comm_honest);
    w.key("cross_evaluations").value(r.cross_evals);
    w.end_object();
  }
  w.key("rounds").value(static_cast<std::uint64_t>(r.rounds.size()));
  w.key("rounds_mode").value(s.rounds);
  w.key("mean_round_duration_seconds");
  optional_value(w, r.mean_round_duration_seconds);
  w.key("mean_round_period_seconds");
  optional_value(w, r.mean_round_period_seconds);
  w.key("target_win_ratio").value(s.target_win_ratio);
  w.key("time_to_target_seconds");
  optional_value(w, r.time_to_target_seconds);
  w.key("episode_at_target");
  if (r.episode_at_target)
    w.value(*r.episode_at_target);
  else
    w.null();
  w.key("aggregation").begin_object();
  w.key("aggregator").value(s.aggregator.name);
  w.key("scope").value(s.aggregator.scope);
  w.key("replies").value(r.aggregated_replies);
  w.key("fallback_replies").value(r.fallback_replies);
  w.end_object();
  w.key("late_updates").value(r.late_updates);
  w.key("reply_timeouts").value(r.reply_timeouts);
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
  std::string out = "episode,agent,return,steps,win,progress,sim_time,interval\n";
  char buf[200];
  for (const auto& e : r.episodes) {
    std::snprintf(buf, sizeof buf, "%d,%d,%s,%d,%d,%s,%s,%d\n", e.episode, e.agent,
                  json_number(e.total_reward).c_str(), e.steps, e.win ? 1 : 0,
                  json_number(e.progress).c_str(), json_number(to_seconds(e.sim_time)).c_str(),
                  e.interval);
    out += buf;
  }
  return out;
}

std::string consensus_csv(const RunResult& r) {
  std::string out = "round,sim_time,norm,std\n";
  for (const auto& c : r.consensus)
    out += std::to_string(c.round) + "," + json_number(to_seconds(c.time)) + "," +
           json_number(c.norm) + "," + json_number(c.std) + "\n";
  return out;
}

std::string intervals_csv(const Scenario& s, const RunResult& r) {
  // Wide: one row per episode, one column per agent.
  std::vector<std::vector<int>> iv(static_cast<std::size_t>(s.episodes),
                                   std::vector<int>(s.n_agents, 0));
  for (const auto& e : r.episodes) iv[e.episode - 1][e.agent] = e.interval;
  std::string out = "episode";
  for (int i = 0; i < s.n_agents; ++i) out += ",agent" + std::to_string(i);
  out += "\n";
  for (int k = 0; k < s.episodes; ++k) {
    out += std::to_string(k + 1);
    for (int i = 0; i < s.n_agents; ++i) out += "," + std::to_string(iv[k][i]);
    out += "\n";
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
  if (r.coma) write_file_atomic(dir + "/intervals.csv", intervals_csv(s, r));
  write_file_atomic(dir + "/consensus.csv", consensus_csv(r));
  if (!r.events_csv.empty()) write_file_atomic(dir + "/events.csv", r.events_csv);
  if (!r.trajectories_svg.empty()) write_file_atomic(dir + "/trajectories.svg", r.trajectories_svg);
  write_file_atomic(dir + "/summary.json", summary_json(s, r));
}

}  // namespace fedrl
