// The client: an agent's episodes (deferred work, Simulation::defer), its updates to the server,
// the evaluations the server asks of it and the replies it receives (federation.hpp).
#include <algorithm>

#include "engine/check.hpp"
#include "federation/federation_impl.hpp"

namespace fedrl {

AttackInput Federation::attack_input(Agent& a, const HonestView* honest) {
  if (server_)  // gradient space: what the adversary knows is its own estimate
    return AttackInput{zeros_,       a.gradient, false, zeros_,    zeros_, SmoothingWeights{},
                       a.rng_attack, honest,     true,  &a.tensors};
  return AttackInput{initial_,        a.policy->params(), a.exchanged,  a.last_sent,
                     a.last_received, a.last_weights,     a.rng_attack, honest,
                     a.estimate_own,  &a.tensors};
}

bool Federation::attacking(const Agent& a) const {
  return a.attack != nullptr && a.episode >= a.attack_start;
}

void Federation::begin_episode(int i) {
  const Time online = cfg_.availability.online_at(i, sim_.now());
  if (online > sim_.now()) {  // offline: the episode begins when the agent is back
    sim_.schedule_at(online, [this, i] { begin_episode(i); });
    return;
  }
  Agent& a = *agents_[i];
  if (begin_hook_) begin_hook_(i, a.episode, *a.policy);
  const int k = ++a.episode;
  sim_.trace().record(sim_.now(), k_begin_, i, k);
  const bool atk = attacking(a);
  const bool atk_trains = atk && a.attack->trains();
  a.env->set_objective(atk_trains ? a.attack->objective() : Objective::kNormal);
  // An attacking adversary that does not train runs no episode (unless it estimates the honest
  // mean by its own parameters before its first exchange: then it trains honestly); everyone
  // else trains (an attacking adversary with the policy it acts with and on the experience as it
  // rewrites it). The episode and its update touch only this agent: they are deferred work
  // (Simulation::defer), run with the other agents' that begin at this time, maybe on several
  // threads; the episode's record and end are then carried in, in the order the agents began.
  // Under a gradient strategy every agent samples its batch with the server's theta (an attack
  // then reads its own gradient estimate as what it knows).
  const bool trains = server_ != nullptr || !atk || atk_trains || (a.estimate_own && !a.exchanged);
  a.outcome = EpisodeOutcome{};
  a.outcome.trajectories = trains ? 1 : 0;  // the work sets a batch's count
  a.has_update = false;
  // An honest agent that will (by the interval it knows now) send its parameters at the end of
  // the episode has them copied for the update message by the deferred work too: they do not
  // change between the work and the episode's end (replies come only to a waiting agent).
  const bool prepare = a.attack == nullptr && strategy_->communicates(a.comm, k);
  Simulation::Handler work;
  if (trains || prepare) {
    work = [this, i, trains, atk_trains, prepare] {
      Agent& ag = *agents_[i];
      if (trains) {
        // One trajectory and probability buffer per thread serve every episode on it (their
        // capacity stays). The gradient reuses the probabilities the agent acted with when its
        // own policy acted on experience no attack rewrites.
        const Policy* actor = atk_trains ? ag.attack->actor(*ag.env) : nullptr;
        const Policy& acting = actor != nullptr ? *actor : *ag.policy;
        const int batch = server_ ? ag.batch : ag.learner.config().batch;
        if (server_ || batch > 1) {  // GPOMDP over a batch of episodes
          thread_local std::vector<Trajectory> trajs;
          thread_local std::vector<EpisodeOutcome> outs;
          trajs.resize(static_cast<std::size_t>(batch));
          outs.clear();
          for (Trajectory& traj : trajs) {
            traj.clear();
            outs.push_back(
                run_episode(*ag.env, acting, ag.rng_train, false, cfg_.max_steps, &traj));
            if (atk_trains) ag.attack->rewrite(traj, ag.rng_attack);
          }
          ag.outcome = batch_outcome(outs);
          if (server_)  // a gradient strategy: the estimate is what the agent sends, no local step
            ag.learner.batch_gradient(*ag.policy, trajs, ag.gradient);
          else  // one update
            ag.learner.update_batch(*ag.policy, trajs);
        } else {
          thread_local Trajectory traj;
          thread_local std::vector<double> probs;
          traj.clear();
          probs.clear();
          std::vector<double>* acted = atk_trains ? nullptr : &probs;
          ag.outcome =
              run_episode(*ag.env, acting, ag.rng_train, false, cfg_.max_steps, &traj, acted);
          if (atk_trains) ag.attack->rewrite(traj, ag.rng_attack);
          ag.learner.update(*ag.policy, traj, acted);
        }
      }
      if (prepare) {
        ag.update = server_ ? ag.gradient : ag.policy->params();
        ag.has_update = true;
      }
    };
  }
  a.end_ticket = sim_.reserve();  // where the end event goes among equal-time events
  a.begin_comm = a.comm;
  // The handlers capture no more than fits in a std::function without a heap block (two per
  // agent and episode): the rest waits in the agent.
  sim_.defer(std::move(work), [this, i] {
    Agent& ag = *agents_[i];
    const EpisodeOutcome& out = ag.outcome;
    records_.push_back(EpisodeRecord{ag.episode, i, out.total_reward, out.steps, out.win,
                                     out.progress, 0, ag.begin_comm, out.trajectories});
    ag.record = records_.size() - 1;
    if (episode_hook_) episode_hook_(records_.size());
    const Time duration = ag.update_time + ag.step_time * out.steps;
    sim_.schedule_reserved(
        ag.end_ticket, cfg_.availability.finish(i, sim_.now(), duration),
        [this, i] {
          EpisodeRecord& rec = records_[agents_[i]->record];
          rec.sim_time = sim_.now();
          // The interval it decides with (a late reply may have set it).
          rec.interval = agents_[i]->comm;
          end_episode(i);
        },
        Sync::kCompleteDeferred);
  });
}

void Federation::next_or_finish(int i) {
  Agent& a = *agents_[i];
  if (a.episode >= cfg_.episodes) {
    a.done = true;
    // Rounds after its last update may expect it if its interval was stale (a reply that came too
    // late or was lost: only with a reply timeout); they are told not to wait.
    if (cfg_.reply_timeout > 0 && a.sent_round < cfg_.episodes) {
      auto body = std::make_shared<MessageBody>();
      body->previous = a.sent_round;
      send(i, kServerNode, kDone, cfg_.episodes, std::move(body));
    }
    return;
  }
  begin_episode(i);
}

void Federation::end_episode(int i) {
  Agent& a = *agents_[i];
  const int k = a.episode;
  sim_.trace().record(sim_.now(), k_end_, i, k);
  if (!strategy_->communicates(a.comm, k)) {
    next_or_finish(i);
    return;
  }
  auto body = std::make_shared<MessageBody>();
  body->has_theta = true;
  if (attacking(a) && a.attack->omniscient()) {
    body->deferred = true;  // filled when the server uses it (fill)
  } else if (attacking(a)) {
    body->theta = a.attack->share(attack_input(a, nullptr));
    a.last_sent = body->theta;
  } else if (a.has_update) {  // copied by the episode's deferred work (begin_episode)
    body->theta.swap(a.update);
    a.has_update = false;
  } else {
    body->theta = a.policy->params();
    if (a.attack != nullptr) a.last_sent = body->theta;  // only attacks read it
  }
  if (attacking(a) && a.attack_sent < 0) {
    a.attack_sent = sim_.now();
    a.attack_round = k;
  }
  body->previous = a.sent_round;
  a.sent_round = k;
  a.waiting = true;
  a.wait_round = k;
  if (cfg_.reply_timeout > 0) {
    a.timeout = after(cfg_.reply_timeout, [this, i, k] {
      Agent& ag = *agents_[i];
      if (!ag.waiting || ag.wait_round != k) return;
      ag.waiting = false;
      ++counters_.reply_timeouts;
      sim_.trace().record(sim_.now(), k_timeout_, i, k);
      next_or_finish(i);  // goes on with its own parameters
    });
  }
  send(i, kServerNode, kUpdate, k, std::move(body));
}

void Federation::on_eval_request(int i, const Message& m) {
  Agent& a = *agents_[i];
  const auto& p = *std::static_pointer_cast<const MessageBody>(m.payload);
  auto policy = a.policy->clone();
  policy->params() = p.theta;
  auto env = a.env->clone();
  env->set_objective(Objective::kNormal);
  double total = 0.0;
  long steps = 0;
  const int episodes = std::max(1, cfg_.coma().eval_episodes);
  for (int e = 0; e < episodes; ++e) {
    const EpisodeOutcome o =
        run_episode(*env, *policy, a.rng_eval, cfg_.coma().eval_greedy, cfg_.max_steps, nullptr);
    total += o.total_reward;
    steps += o.steps;
  }
  auto res = std::make_shared<MessageBody>();
  res->target = p.target;
  // The secondary attack: an attacking adversary reports a fake reward.
  res->reward = attacking(a) && a.fake_eval ? a.fake_eval_reward : total / episodes;
  sim_.trace().record(sim_.now(), k_eval_, i, p.target, steps);
  const long k = m.round;
  const Time done = cfg_.availability.finish(i, sim_.now(), mul_time(a.step_time, steps));
  at(done, [this, i, k, res = std::move(res)]() mutable {
    send(i, kServerNode, kEvalResult, k, std::move(res));
  });
}

void Federation::on_reply(int i, const Message& m) {
  Agent& a = *agents_[i];
  const auto& p = *std::static_pointer_cast<const MessageBody>(m.payload);
  if (!a.waiting || a.wait_round != m.round) {
    // After its timeout: too late for the parameters, but the newest reply it got still tells it
    // the interval the server expects (else an agent that timed out in a barrier round would keep
    // a stale interval for good).
    if (m.round > a.comm_round) {
      a.comm = p.comm;
      a.comm_round = m.round;
    }
    return;
  }
  sim_.cancel(a.timeout);
  a.waiting = false;
  a.comm_round = m.round;
  if (p.has_theta) {
    a.exchanged = true;
    if (a.attack != nullptr) a.last_received = p.theta;  // only attacks read it
    a.last_weights = p.weights;
    // Everyone continues from theta^+, except an OppositeGoal-like adversary that is (about
    // to be) attacking: it keeps training its own parameters.
    const bool keeps_own =
        a.attack != nullptr && a.attack->keeps_own() && a.episode + 1 >= a.attack_start;
    if (!keeps_own || server_ != nullptr) {  // a gradient strategy's agents hold the server's
      // A reply is read once, by its agent: when the message is its payload's only holder, the
      // agent takes theta^+ and leaves its old parameters to be freed with the payload (the same
      // values as a copy, without writing 8 bytes per parameter again).
      if (m.payload.use_count() == 1)
        a.policy->params().swap(const_cast<Params&>(p.theta));
      else
        a.policy->params() = p.theta;
    }
  }
  a.comm = p.comm;
  if (server_) {
    a.batch = p.batch;
    a.version = p.version;
  }
  next_or_finish(i);
}

}  // namespace fedrl
