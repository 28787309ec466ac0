#include "scenarios/runner.hpp"

#include <chrono>

#include "agents/episode.hpp"
#include "analysis/metrics.hpp"
#include "engine/check.hpp"
#include "engine/simulation.hpp"
#include "network/network_model.hpp"
#include "network/network_spec.hpp"
#include "scenarios/environments.hpp"

namespace fedrl {

RunResult run_once(const Scenario& s, const ProgressFn& progress) {
  const auto wall0 = std::chrono::steady_clock::now();
  Simulation sim;
  auto net = make_network(s.network, s.n_agents, s.seed);

  FederationConfig fc;
  fc.seed = s.seed;
  fc.episodes = s.episodes;
  fc.max_steps = s.max_steps;
  fc.alpha_schedule = s.alpha_schedule;
  fc.alpha_t = s.alpha_t;
  fc.aggregation_time = from_seconds(s.aggregation_time);
  fc.header_bytes = static_cast<std::uint64_t>(s.network.header_bytes);
  fc.bytes_per_value = static_cast<std::uint64_t>(s.network.bytes_per_value);
  fc.learner = s.learner;

  std::vector<AgentSetup> setups;
  for (int i = 0; i < s.n_agents; ++i) {
    AgentSetup a;
    a.env = make_environment(s, i);
    a.policy = make_policy(s, *a.env);
    a.policy->params().setConstant(s.init_value);
    for (const auto& adv : s.adversaries) {
      if (adv.agent != i) continue;
      a.attack = make_attack(adv.attack);
      FEDRL_CHECK(a.attack != nullptr);
      a.attack_start = adv.start_episode;
    }
    a.step_time = from_seconds(s.step_time[i]);
    a.update_time = from_seconds(s.update_time[i]);
    setups.push_back(std::move(a));
  }
  Federation fed(sim, *net, fc, std::move(setups));
  fed.start();
  if (progress) {
    // Run in slices of simulated time so progress can be reported between them; slicing does
    // not change the order of events.
    const double total = static_cast<double>(s.episodes) * s.n_agents;
    Time slice = milliseconds(100);
    while (sim.has_work()) {
      sim.run_until(sim.now() + slice);
      progress(static_cast<double>(fed.episodes().size()) / total);
    }
  } else {
    sim.run();
  }
  FEDRL_CHECK(fed.finished());

  RunResult r;
  r.sim_time_seconds = to_seconds(sim.last_event_time());
  r.events = sim.events_executed();
  const NetworkStats& ns = net->stats();
  r.messages = ns.messages;
  r.bytes = ns.bytes;
  r.retransmissions = ns.retransmissions;
  r.lost = ns.lost;
  r.episodes = fed.episodes();
  r.rounds = fed.rounds();

  // Evaluation of each agent's final parameters in its own environment.
  std::vector<const Params*> honest;
  std::vector<double> wr, twr;
  for (int i = 0; i < s.n_agents; ++i) {
    AgentSummary a;
    a.id = i;
    a.role = "honest";
    for (const auto& adv : s.adversaries)
      if (adv.agent == i) a.role = "adversary:" + adv.attack.name;
    a.environment = fed.environment(i).name();
    auto env = fed.environment(i).clone();
    env->set_objective(Objective::kNormal);
    Rng rng = Rng::stream(s.seed, static_cast<std::uint64_t>(i), "eval");
    int wins = 0;
    double ret = 0.0;
    for (int e = 0; e < s.eval_episodes; ++e) {
      const EpisodeOutcome o =
          run_episode(*env, fed.policy(i), rng, s.eval_greedy, s.max_steps, nullptr);
      wins += o.win ? 1 : 0;
      ret += o.total_reward;
    }
    a.win_ratio = s.eval_episodes > 0 ? static_cast<double>(wins) / s.eval_episodes : 0.0;
    a.eval_return = s.eval_episodes > 0 ? ret / s.eval_episodes : 0.0;
    int tw = 0, tn = 0;
    for (const auto& rec : r.episodes)
      if (rec.agent == i) {
        ++tn;
        tw += rec.win ? 1 : 0;
      }
    a.train_win_ratio = tn > 0 ? static_cast<double>(tw) / tn : 0.0;
    a.bytes_sent = ns.bytes_sent_by[i];
    a.messages_sent = ns.messages_sent_by[i];
    a.bytes_received = ns.bytes_received_by[i];
    if (!fed.is_adversary(i)) {
      honest.push_back(&fed.params(i));
      wr.push_back(a.win_ratio);
      twr.push_back(a.train_win_ratio);
    }
    r.agents.push_back(a);
  }
  r.win_ratio = mean(wr);
  r.train_win_ratio = mean(twr);
  const Params consensus = mean_params(honest);
  r.consensus_std = element_std(consensus);
  r.consensus_norm = consensus.norm();

  Fingerprint pf;
  for (int i = 0; i < s.n_agents; ++i) {
    const Params& p = fed.params(i);
    pf.add_u64(static_cast<std::uint64_t>(p.size()));
    for (Eigen::Index j = 0; j < p.size(); ++j) pf.add_double(p[j]);
  }
  r.params_fingerprint = pf.hex();
  Fingerprint& tf = sim.trace().fingerprint();
  tf.add_string(r.params_fingerprint);
  r.fingerprint = tf.hex();
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

RunResult run_scenario(const Scenario& s, const ProgressFn& progress) {
  const bool twin = s.baseline && !s.adversaries.empty();
  ProgressFn first, second;
  if (progress) {
    first = [&](double f) { progress(twin ? 0.5 * f : f); };
    second = [&](double f) { progress(0.5 + 0.5 * f); };
  }
  RunResult r = run_once(s, first);
  if (twin) {
    const RunResult b = run_once(s.honest_twin(), second);
    r.baseline_win_ratio = b.win_ratio;
    r.p_sa = probability_successful_attack(r.win_ratio, b.win_ratio);
    r.wall_seconds += b.wall_seconds;
  }
  return r;
}

}  // namespace fedrl
