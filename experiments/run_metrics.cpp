// Detection and timing metrics of a run, from the server's flag decisions and the records
// (run_metrics.hpp).
#include "experiments/run_metrics.hpp"

#include <algorithm>
#include <iterator>
#include <map>
#include <set>

#include "federation/aggregators/aggregator.hpp"

namespace fedrl {

// Detection (SPEC 11, 13) from the server's flag decisions: when each adversary was flagged for
// good against when it sent its first attacking update, and how often honest agents were flagged.
// Units that mean the same under sync, deadline and async rounds: latency in episodes is the
// median over honest agents of the episodes each completed from the attack's start (its first
// attacking update, inclusive) to the decision (inclusive), the adversary's own count beside it;
// false alarms are per honest agent-episode (flagged when the episode ended: its agent's flag at
// that time), ComA's pre-train episodes counted apart.
void compute_detection(const Scenario& s, const Federation& fed, RunResult& r) {
  const FederationConfig& f = s.federation;
  const bool detector = f.detector.name != "none";
  r.detection = true;
  r.detector = detector ? f.detector.name : f.strategy.name;
  r.response = detector && f.response == ResponseKind::kExclude ? "exclude" : "interval";
  const int n = s.n_agents;
  const auto& decisions = fed.decisions();
  r.decisions = decisions.size();
  std::vector<std::vector<const DetectionDecision*>> by_agent(static_cast<std::size_t>(n));
  for (const auto& d : decisions) by_agent[static_cast<std::size_t>(d.agent)].push_back(&d);
  std::vector<std::vector<const EpisodeRecord*>> ended(static_cast<std::size_t>(n));
  for (const auto& e : r.episodes) ended[static_cast<std::size_t>(e.agent)].push_back(&e);
  for (auto& e : ended)
    std::stable_sort(e.begin(), e.end(), [](const EpisodeRecord* a, const EpisodeRecord* b) {
      return a->sim_time < b->sim_time;
    });
  auto ended_by = [&](int i, Time t, bool inclusive) {  // agent i's episodes ended by t
    const auto& e = ended[static_cast<std::size_t>(i)];
    const auto at =
        inclusive ? std::upper_bound(e.begin(), e.end(), t,
                                     [](Time x, const EpisodeRecord* p) { return x < p->sim_time; })
                  : std::lower_bound(e.begin(), e.end(), t, [](const EpisodeRecord* p, Time x) {
                      return p->sim_time < x;
                    });
    return static_cast<long>(at - e.begin());
  };
  std::set<long> rounds;  // the rounds the server held
  for (const auto& rr : r.rounds) rounds.insert(rr.round);
  auto rounds_in = [&](long lo, long hi) {  // server rounds k with lo <= k <= hi
    return hi < lo
               ? 0L
               : static_cast<long>(std::distance(rounds.lower_bound(lo), rounds.upper_bound(hi)));
  };
  std::vector<int> honest;
  for (int i = 0; i < n; ++i)
    if (!fed.is_adversary(i)) honest.push_back(i);
  const int pretrain = fed.strategy().pretrain_rounds();
  r.pretrain_episodes = pretrain;
  long flagged = 0, flagged_pretrain = 0;
  for (int i = 0; i < n; ++i) {
    const auto& ds = by_agent[static_cast<std::size_t>(i)];
    if (fed.is_adversary(i)) {
      AdversaryDetection d;
      d.agent = i;
      d.attack_start_episode = fed.attack_start(i);
      const std::optional<Time> sent = fed.attack_sent(i);
      if (sent) {
        d.attack_start_seconds = to_seconds(*sent);
        d.attack_start_round = fed.attack_round(i);
      }
      for (const DetectionDecision* dec : ds)
        if (sent && dec->time >= *sent) {
          ++d.decisions_attacking;
          d.decisions_attacking_flagged += dec->flagged ? 1 : 0;
        }
      // The decision from which it stays flagged: the one after its last clearing.
      std::size_t from = ds.size();
      while (from > 0 && ds[from - 1]->flagged) --from;
      if (from < ds.size()) {
        const DetectionDecision& at = *ds[from];
        d.detected_round = at.round;
        d.detected_seconds = to_seconds(at.time);
        d.latency_adversary_episodes =
            static_cast<int>(ended_by(i, at.time, true)) - (d.attack_start_episode - 1);
        d.flagged_before_attack = !sent || at.time < *sent;
        if (sent) {
          d.latency_seconds = to_seconds(at.time - *sent);
          const long ka = *d.attack_start_round;
          d.latency_rounds =
              at.round >= ka ? rounds_in(ka, at.round) : -rounds_in(at.round, ka - 1);
          // Honest episodes ended in [attack start, decision], or minus those in [decision,
          // attack start) when the decision came first.
          std::vector<double> counts;
          for (int h : honest)
            counts.push_back(static_cast<double>(
                at.time >= *sent ? ended_by(h, at.time, true) - ended_by(h, *sent, false)
                                 : -(ended_by(h, *sent, false) - ended_by(h, at.time, false))));
          if (!counts.empty()) d.latency_episodes = median_in_place(counts);
        }
      }
      r.detection_adversaries.push_back(d);
    } else {
      HonestDetection h;
      h.agent = i;
      std::size_t next = 0;
      bool state = false;
      for (const EpisodeRecord* e : ended[static_cast<std::size_t>(i)]) {
        while (next < ds.size() && ds[next]->time <= e->sim_time) state = ds[next++]->flagged;
        if (e->episode <= pretrain) {
          ++h.pretrain_episodes;
          h.pretrain_episodes_flagged += state ? 1 : 0;
        } else {
          ++h.episodes;
          h.episodes_flagged += state ? 1 : 0;
        }
      }
      h.flagged_at_end = !ds.empty() && ds.back()->flagged;
      flagged += h.episodes_flagged;
      flagged_pretrain += h.pretrain_episodes_flagged;
      r.honest_agent_episodes += h.episodes;
      r.honest_agent_episodes_pretrain += h.pretrain_episodes;
      r.honest_flagged_at_end += h.flagged_at_end ? 1 : 0;
      r.detection_honest.push_back(h);
    }
  }
  if (r.honest_agent_episodes > 0)
    r.false_alarm_rate = static_cast<double>(flagged) / r.honest_agent_episodes;
  if (r.honest_agent_episodes_pretrain > 0)
    r.false_alarm_rate_pretrain =
        static_cast<double>(flagged_pretrain) / r.honest_agent_episodes_pretrain;
  // Mean communication intervals (ComA after pre-train; the interval response over the run).
  if (!r.intervals) return;
  const int from_episode = fed.strategy().pretrain_rounds();
  double adv_sum = 0, hon_sum = 0;
  long adv_n = 0, hon_n = 0;
  for (const auto& e : r.episodes) {
    if (e.episode <= from_episode) continue;
    (fed.is_adversary(e.agent) ? adv_sum : hon_sum) += e.interval;
    ++(fed.is_adversary(e.agent) ? adv_n : hon_n);
  }
  if (adv_n > 0) r.mean_comm_adversarial = adv_sum / adv_n;
  if (hon_n > 0) r.mean_comm_honest = hon_sum / hon_n;
}

// Round times, and the simulated time at which the honest agents' training win ratio (each
// over its last `window` episodes, averaged over honest agents) first reaches the target.
void compute_timing(const Scenario& s, const Federation& fed, RunResult& r) {
  double dur = 0, period = 0;
  long nd = 0, np = 0;
  Time last_close = -1;
  for (const auto& rr : r.rounds) {
    dur += to_seconds(rr.closed - rr.opened);
    ++nd;
    if (last_close >= 0 && rr.closed > last_close) {
      period += to_seconds(rr.closed - last_close);
      ++np;
    }
    last_close = std::max(last_close, rr.closed);
  }
  if (nd > 0) r.mean_round_duration_seconds = dur / nd;
  if (np > 0) r.mean_round_period_seconds = period / np;
  const int window = s.target_window;
  std::vector<const EpisodeRecord*> order;
  for (const auto& e : r.episodes) order.push_back(&e);
  std::stable_sort(order.begin(), order.end(), [](const EpisodeRecord* a, const EpisodeRecord* b) {
    return a->sim_time < b->sim_time;
  });
  std::vector<std::vector<int>> wins(s.n_agents);
  std::vector<int> sum(s.n_agents, 0);
  int honest = 0;
  for (int i = 0; i < s.n_agents; ++i) honest += fed.is_adversary(i) ? 0 : 1;
  int ready = 0;
  long total = 0;  // sum of sum[i] over honest agents
  for (const EpisodeRecord* e : order) {
    if (fed.is_adversary(e->agent)) continue;
    auto& w = wins[e->agent];
    w.push_back(e->win ? 1 : 0);
    sum[e->agent] += e->win ? 1 : 0;
    total += e->win ? 1 : 0;
    if (static_cast<int>(w.size()) > window) {
      sum[e->agent] -= w[w.size() - 1 - window];
      total -= w[w.size() - 1 - window];
    }
    if (static_cast<int>(w.size()) == window) ++ready;
    if (ready < honest) continue;
    // The exact ratio, from integers, decides when it is clearly short of the target; near it, the
    // mean is summed as always (agent order), so the reported time does not depend on this
    // shortcut.
    if (static_cast<double>(total) / window / honest < s.target_win_ratio - 1e-9) continue;
    double m = 0;
    for (int i = 0; i < s.n_agents; ++i)
      if (!fed.is_adversary(i)) m += static_cast<double>(sum[i]) / window;
    if (m / honest >= s.target_win_ratio) {
      r.time_to_target_seconds = to_seconds(e->sim_time);
      r.episode_at_target = e->episode;
      break;
    }
  }
}

void compute_returns(const Scenario& s, const Federation& fed, RunResult& r) {
  const auto rounds = static_cast<std::size_t>(s.episodes) + 1;
  // Per round k (from 1): the honest agents' training returns; the trajectories that count per
  // agent: the honest agents' own (MT-FedRL), or, under a gradient strategy, every agent's and
  // the server's over the agents and the server (FedPG-BR's accounting: (B_t K + b N_t) / (K + 1);
  // fedpg: B).
  const bool gradients = fed.server_policy() != nullptr;
  std::vector<double> ret(rounds, 0.0), sampled(rounds, 0.0), server(rounds, 0.0);
  std::vector<int> count(rounds, 0), counted(rounds, 0);
  std::vector<Time> at(rounds, 0);
  for (const EpisodeRecord& e : r.episodes) {
    const auto k = static_cast<std::size_t>(e.episode);
    const bool honest = !fed.is_adversary(e.agent);
    if (honest || gradients) {
      sampled[k] += e.trajectories;
      ++counted[k];
    }
    if (!honest) continue;
    ret[k] += e.total_reward;
    ++count[k];
    at[k] = std::max(at[k], e.sim_time);
  }
  for (const RoundRecord& rr : r.rounds)
    if (rr.round >= 1 && static_cast<std::size_t>(rr.round) < rounds)
      server[static_cast<std::size_t>(rr.round)] += static_cast<double>(rr.server_trajectories);
  std::vector<double> per(rounds, 0.0);  // cumulative trajectories per agent after round k
  for (std::size_t k = 1; k < rounds; ++k) {
    const int m = counted[k] + (server[k] > 0 ? 1 : 0);
    per[k] = per[k - 1] + (m > 0 ? (sampled[k] + server[k]) / m : 0.0);
  }
  for (std::size_t k = 1; k < rounds; ++k) {
    if (count[k] == 0) continue;
    if (ret[k] / count[k] >= s.target_return) {
      r.trajectories_to_target = per[k];
      r.seconds_to_target_return = to_seconds(at[k]);
      break;
    }
  }
  if (gradients && s.federation.rounds == RoundMode::kAsync) {
    // Async: the server's curve point k is taken at its k K-th gradient, when the agents stand at
    // different rounds: the trajectories per agent sampled by then, (all agents' + the server's)
    // / (K + 1 if the server samples).
    bool server_samples = false;
    for (const RoundRecord& rr : r.rounds) server_samples |= rr.server_trajectories > 0;
    const double m = static_cast<double>(s.n_agents) + (server_samples ? 1.0 : 0.0);
    for (CurvePoint& c : r.curve) {
      double total = 0.0;
      for (const EpisodeRecord& e : r.episodes)
        if (e.sim_time <= c.time) total += e.trajectories;
      for (const RoundRecord& rr : r.rounds)
        if (rr.opened <= c.time) total += static_cast<double>(rr.server_trajectories);
      c.trajectories = total / m;
    }
  } else {
    for (CurvePoint& c : r.curve) c.trajectories = per[static_cast<std::size_t>(c.round)];
  }
  // Per curve round, the mean greedy return of the honest agents' policies (or the server's).
  std::map<int, std::pair<double, int>> sums;  // round -> (return sum, points)
  for (const CurvePoint& c : r.curve) {
    if (c.agent >= 0 && fed.is_adversary(c.agent)) continue;
    auto& [sum, points] = sums[c.round];
    sum += c.eval_return;
    ++points;
  }
  for (const auto& [round, sum] : sums)
    if (sum.first / sum.second >= s.target_return) {
      r.curve_trajectories_to_target = per[static_cast<std::size_t>(round)];
      for (const CurvePoint& c : r.curve)  // the point's own count (async: by its time)
        if (c.round == round && c.agent < 0) r.curve_trajectories_to_target = c.trajectories;
      break;
    }
}

}  // namespace fedrl
