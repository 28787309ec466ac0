#include "experiments/outputs.hpp"

#include <fmt/compile.h>
#include <fmt/core.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <stdexcept>

#include "analysis/json.hpp"
#include "engine/csv.hpp"
#include "engine/files.hpp"
#include "engine/fingerprint.hpp"
#include "engine/process.hpp"

namespace fedrl {

namespace {
template <class T>
Json optional_json(const std::optional<T>& v) {
  return v ? Json(*v) : Json(nullptr);
}

}  // namespace

namespace {
// The first adversary's detection latency in episodes, seconds or rounds; "" if none or never
// flagged for good.
std::string detection_first(const RunResult& r, const std::string& what) {
  if (r.detection_adversaries.empty()) return "";
  const auto& d = r.detection_adversaries.front();
  if (what == "episodes") return d.latency_episodes ? csv_number(*d.latency_episodes) : "";
  if (what == "adversary_episodes")
    return d.latency_adversary_episodes ? std::to_string(*d.latency_adversary_episodes) : "";
  if (what == "rounds") return d.latency_rounds ? std::to_string(*d.latency_rounds) : "";
  if (what == "before") return d.detected_seconds ? (d.flagged_before_attack ? "1" : "0") : "";
  return d.latency_seconds ? csv_number(*d.latency_seconds) : "";
}
// 1 if every adversary ends flagged, 0 if not; "" without detection or adversaries.
std::string detection_all(const RunResult& r) {
  if (!r.detection || r.detection_adversaries.empty()) return "";
  for (const auto& d : r.detection_adversaries)
    if (!d.detected_seconds) return "0";
  return "1";
}
// The share of the decisions about adversaries, from each one's attack start, that flagged it;
// "" without detection, adversaries or such decisions.
std::string detection_adversary_flagged(const RunResult& r) {
  long all = 0, flagged = 0;
  for (const auto& d : r.detection_adversaries) {
    all += d.decisions_attacking;
    flagged += d.decisions_attacking_flagged;
  }
  return r.detection && all > 0 ? csv_number(static_cast<double>(flagged) / all) : "";
}
}  // namespace

std::vector<std::pair<std::string, std::string>> metric_columns(const RunResult& r) {
  auto opt = [](const std::optional<double>& v) { return v ? csv_number(*v) : std::string(); };
  return {{"win_ratio", csv_number(r.win_ratio)},
          {"train_win_ratio", csv_number(r.train_win_ratio)},
          {"baseline_win_ratio", opt(r.baseline_win_ratio)},
          {"p_sa", opt(r.p_sa)},
          {"eval_return", csv_number(r.eval_return)},
          {"baseline_eval_return", opt(r.baseline_eval_return)},
          {"trajectories_to_target", opt(r.trajectories_to_target)},
          {"curve_trajectories_to_target", opt(r.curve_trajectories_to_target)},
          {"consensus_std", csv_number(r.consensus_std)},
          {"consensus_norm", csv_number(r.consensus_norm)},
          {"policy_disagreement", opt(r.policy_disagreement)},
          {"mean_safe_flight", opt(r.mean_safe_flight)},
          {"baseline_mean_safe_flight", opt(r.baseline_mean_safe_flight)},
          {"sim_time_seconds", csv_number(r.sim_time_seconds)},
          {"mean_round_period_seconds", opt(r.mean_round_period_seconds)},
          {"time_to_target_seconds", opt(r.time_to_target_seconds)},
          {"mean_comm_adversarial", opt(r.mean_comm_adversarial)},
          {"mean_comm_honest", opt(r.mean_comm_honest)},
          {"detection_latency_episodes", detection_first(r, "episodes")},
          {"detection_latency_adversary_episodes", detection_first(r, "adversary_episodes")},
          {"detection_latency_seconds", detection_first(r, "seconds")},
          {"detection_latency_rounds", detection_first(r, "rounds")},
          {"detection_flagged_before_attack", detection_first(r, "before")},
          {"detection_all_flagged", detection_all(r)},
          {"detection_false_alarm_rate", opt(r.false_alarm_rate)},
          {"detection_adversary_flagged_rate", detection_adversary_flagged(r)},
          {"detection_honest_flagged_at_end",
           r.detection ? std::to_string(r.honest_flagged_at_end) : std::string()},
          {"events", std::to_string(r.events)},
          {"messages", std::to_string(r.messages)},
          {"bytes", std::to_string(r.bytes)},
          {"fingerprint", r.fingerprint},
          {"params_fingerprint", r.params_fingerprint}};
}

std::string summary_json(const Scenario& s, const RunResult& r) {
  Json j;
  j["fedrl_version"] = FEDRL_VERSION;
  j["fingerprint_epoch"] = kFingerprintEpoch;
  j["allocator"] = allocator_name();
  j["scenario"] = s.params.file();
  j["name"] = s.name;
  j["seed"] = static_cast<std::uint64_t>(s.seed);
  j["config"] = config_object(s.params);
  j["win_ratio"] = r.win_ratio;
  j["train_win_ratio"] = r.train_win_ratio;
  j["baseline_win_ratio"] = optional_json(r.baseline_win_ratio);
  j["p_sa"] = optional_json(r.p_sa);
  j["eval_return"] = r.eval_return;
  j["baseline_eval_return"] = optional_json(r.baseline_eval_return);
  j["target_return"] = s.target_return;
  j["trajectories_to_target"] = optional_json(r.trajectories_to_target);
  j["seconds_to_target_return"] = optional_json(r.seconds_to_target_return);
  j["curve_trajectories_to_target"] = optional_json(r.curve_trajectories_to_target);
  if (!r.progress_metric.empty()) {
    j[r.progress_metric] = optional_json(r.mean_safe_flight);
    j["baseline_" + r.progress_metric] = optional_json(r.baseline_mean_safe_flight);
  }
  j["consensus_std"] = r.consensus_std;
  j["consensus_norm"] = r.consensus_norm;
  j["policy_disagreement"] = optional_json(r.policy_disagreement);
  j["visited_states"] = r.visited_states;
  Json over;
  over["non_finite_agents"] = r.non_finite_agents;
  over["consensus_from_round"] = optional_json(r.consensus_overflow_round);
  over["consensus_from_seconds"] = optional_json(r.consensus_overflow_seconds);
  j["overflow"] = std::move(over);
  Json& agents = j["agents"] = Json::array();
  for (const auto& a : r.agents) {
    Json o;
    o["id"] = a.id;
    o["role"] = a.role;
    o["environment"] = a.environment;
    o["win_ratio"] = a.win_ratio;
    o["train_win_ratio"] = a.train_win_ratio;
    o["eval_return"] = a.eval_return;
    if (a.mean_safe_flight) o[r.progress_metric] = *a.mean_safe_flight;
    o["mean_cycle_seconds"] = a.mean_cycle_seconds;
    if (a.cross_eval_reward_pretrain)
      o["cross_eval_reward_pretrain"] = *a.cross_eval_reward_pretrain;
    if (a.cross_eval_reward) o["cross_eval_reward"] = *a.cross_eval_reward;
    o["messages_sent"] = a.messages_sent;
    o["bytes_sent"] = a.bytes_sent;
    o["bytes_received"] = a.bytes_received;
    agents.push_back(std::move(o));
  }
  j["strategy"] = s.federation.strategy.name;
  if (!r.detection) {
    j["detection"] = nullptr;
  } else {
    Json d;
    d["detector"] = r.detector;
    d["response"] = r.response;
    Json& adv = d["adversaries"] = Json::array();
    for (const auto& a : r.detection_adversaries) {
      Json o;
      o["agent"] = a.agent;
      o["attack_start_episode"] = a.attack_start_episode;
      o["attack_start_round"] = optional_json(a.attack_start_round);
      o["attack_start_seconds"] = optional_json(a.attack_start_seconds);
      o["detected_round"] = optional_json(a.detected_round);
      o["detected_seconds"] = optional_json(a.detected_seconds);
      o["latency_seconds"] = optional_json(a.latency_seconds);
      o["latency_episodes"] = optional_json(a.latency_episodes);
      o["latency_adversary_episodes"] = optional_json(a.latency_adversary_episodes);
      o["latency_rounds"] = optional_json(a.latency_rounds);
      o["flagged_before_attack"] = a.flagged_before_attack;
      o["decisions_attacking"] = a.decisions_attacking;
      o["decisions_attacking_flagged"] = a.decisions_attacking_flagged;
      adv.push_back(std::move(o));
    }
    Json& honest = d["honest"] = Json::array();
    for (const auto& h : r.detection_honest) {
      Json o;
      o["agent"] = h.agent;
      o["episodes"] = h.episodes;
      o["episodes_flagged"] = h.episodes_flagged;
      if (r.pretrain_episodes > 0) {
        o["pretrain_episodes"] = h.pretrain_episodes;
        o["pretrain_episodes_flagged"] = h.pretrain_episodes_flagged;
      }
      o["flagged_at_end"] = h.flagged_at_end;
      honest.push_back(std::move(o));
    }
    d["false_alarm_rate"] = optional_json(r.false_alarm_rate);
    d["honest_agent_episodes"] = r.honest_agent_episodes;
    d["pretrain_episodes"] = r.pretrain_episodes;
    d["false_alarm_rate_pretrain"] = optional_json(r.false_alarm_rate_pretrain);
    d["honest_agent_episodes_pretrain"] = r.honest_agent_episodes_pretrain;
    d["honest_flagged_at_end"] = r.honest_flagged_at_end;
    d["decisions"] = r.decisions;
    d["mean_comm_interval_adversarial"] = optional_json(r.mean_comm_adversarial);
    d["mean_comm_interval_honest"] = optional_json(r.mean_comm_honest);
    d["cross_evaluations"] = r.cross_evals;
    // Agent-rounds of them not decided on: no report on the agent arrived before the barrier
    // closed.
    d["unevaluated"] = r.unevaluated;
    j["detection"] = std::move(d);
  }
  j["rounds"] = static_cast<std::uint64_t>(r.rounds.size());
  j["rounds_mode"] = s.params.get_string("federation.rounds");
  j["mean_round_duration_seconds"] = optional_json(r.mean_round_duration_seconds);
  j["mean_round_period_seconds"] = optional_json(r.mean_round_period_seconds);
  j["target_win_ratio"] = s.target_win_ratio;
  j["time_to_target_seconds"] = optional_json(r.time_to_target_seconds);
  j["episode_at_target"] = optional_json(r.episode_at_target);
  Json agg;
  agg["aggregator"] = s.federation.aggregator.name;
  agg["scope"] = s.federation.aggregator.scope;
  agg["replies"] = r.aggregated_replies;
  agg["fallback_replies"] = r.fallback_replies;
  j["aggregation"] = std::move(agg);
  if (r.gradients) {
    Json g;
    g["server_steps"] = r.server_steps;
    g["staleness_mean"] = r.staleness_mean;
    g["staleness_max"] = r.staleness_max;
    j["gradients"] = std::move(g);
  }
  j["late_updates"] = r.late_updates;
  j["reply_timeouts"] = r.reply_timeouts;
  j["sim_time_seconds"] = r.sim_time_seconds;
  j["wall_seconds"] = r.wall_seconds;
  j["events"] = r.events;
  j["messages"] = r.messages;
  j["bytes"] = r.bytes;
  j["retransmissions"] = r.retransmissions;
  j["lost_messages"] = r.lost;
  j["fingerprint"] = r.fingerprint;
  j["params_fingerprint"] = r.params_fingerprint;
  return json_text(j);
}

namespace {
// csv_number(d) appended to out, without a string per value (episodes.csv has a row per
// agent-episode: 10 million at 100,000 agents x 100 episodes).
void append_number(std::string& out, double d) {
  if (std::isfinite(d))
    fmt::format_to(std::back_inserter(out), FMT_COMPILE("{}"), d);
  else
    out += "null";
}
}  // namespace

std::string episodes_csv(const Scenario&, const RunResult& r) {
  std::string out = "episode,agent,return,steps,win,progress,sim_time,interval,trajectories\n";
  out.reserve(out.size() + 48 * r.episodes.size());
  for (const auto& e : r.episodes) {
    fmt::format_to(std::back_inserter(out), FMT_COMPILE("{},{},"), e.episode, e.agent);
    append_number(out, e.total_reward);
    fmt::format_to(std::back_inserter(out), FMT_COMPILE(",{},{},"), e.steps, e.win ? 1 : 0);
    append_number(out, e.progress);
    out += ',';
    append_number(out, to_seconds(e.sim_time));
    fmt::format_to(std::back_inserter(out), FMT_COMPILE(",{},{}\n"), e.interval, e.trajectories);
  }
  return out;
}

std::string consensus_csv(const RunResult& r) {
  std::string out = "round,sim_time,norm,std\n";
  for (const auto& c : r.consensus)
    fmt::format_to(std::back_inserter(out), "{},{},{},{}\n", c.round,
                   csv_number(to_seconds(c.time)), csv_number(c.norm), csv_number(c.std));
  return out;
}

std::string intervals_csv(const Scenario& s, const RunResult& r) {
  // Wide: one row per episode, one column per agent.
  std::vector<std::vector<int>> iv(static_cast<std::size_t>(s.episodes),
                                   std::vector<int>(s.n_agents, 0));
  for (const auto& e : r.episodes) iv[e.episode - 1][e.agent] = e.interval;
  std::string out = "episode";
  for (int i = 0; i < s.n_agents; ++i) fmt::format_to(std::back_inserter(out), ",agent{}", i);
  out += "\n";
  for (int k = 0; k < s.episodes; ++k) {
    fmt::format_to(std::back_inserter(out), "{}", k + 1);
    for (int i = 0; i < s.n_agents; ++i) fmt::format_to(std::back_inserter(out), ",{}", iv[k][i]);
    out += "\n";
  }
  return out;
}

std::string curve_csv(const RunResult& r) {
  std::string out = "agent,round,trajectories,sim_time,eval_return\n";
  for (const CurvePoint& c : r.curve)
    fmt::format_to(std::back_inserter(out), "{},{},{},{},{}\n", c.agent, c.round,
                   csv_number(c.trajectories), csv_number(to_seconds(c.time)),
                   csv_number(c.eval_return));
  return out;
}

std::string events_csv(const RunResult& r) {
  std::string csv = "time_ns,kind,entity,a,b\n";
  for (const TraceRecord& e : r.event_records)
    fmt::format_to(std::back_inserter(csv), "{},{},{},{},{}\n", e.time, r.event_kinds[e.kind],
                   e.entity, e.a, e.b);
  return csv;
}

void write_outputs(const std::string& dir, const Scenario& s, const RunResult& r) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the output directory: " + ec.message());
  // episodes.csv first: summary.json's presence marks a complete run.
  write_file_atomic(dir + "/episodes.csv", episodes_csv(s, r));
  if (r.intervals) write_file_atomic(dir + "/intervals.csv", intervals_csv(s, r));
  write_file_atomic(dir + "/consensus.csv", consensus_csv(r));
  if (!r.curve.empty()) write_file_atomic(dir + "/curve.csv", curve_csv(r));
  if (s.events) write_file_atomic(dir + "/events.csv", events_csv(r));
  for (const auto& [name, content] : r.files) write_file_atomic(dir + "/" + name, content);
  write_file_atomic(dir + "/summary.json", summary_json(s, r));
}

}  // namespace fedrl
