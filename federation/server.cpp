// The server: rounds opened by their first update and closed by the mode's rule (sync, deadline,
// async), late updates, cross-evaluation barriers, the detector's view of what the server holds,
// and the replies (federation.hpp).
#include <algorithm>
#include <cmath>

#include "engine/check.hpp"
#include "federation/federation_impl.hpp"

namespace fedrl {

std::vector<int> Federation::expected(long k) const {
  std::vector<int> out;
  for (int i = 0; i < num_agents(); ++i)
    if (strategy_->communicates(comm_[i], k)) out.push_back(i);
  return out;
}

bool Federation::all_expected(long k) {
  const auto [it, fresh] = all_expected_.try_emplace(k, true);
  for (int i = 0; i < num_agents() && fresh && it->second; ++i)
    it->second = strategy_->communicates(comm_[i], k);
  return it->second;
}

void Federation::on_update(const Message& m) {
  const int i = m.src;
  const long k = m.round;
  auto p = std::static_pointer_cast<const MessageBody>(m.payload);
  if (!p->deferred) latest_[i] = p;
  arrived_at_[i] = sim_.now();
  arrived_round_[i] = std::max(arrived_round_[i], k);
  skipped(i, p->previous, k);
  auto it = rounds_.find(k);
  // Whether round k expects agent i (a round's expected list is in agent order). A round that was
  // held and is over expects no one.
  const bool over = it == rounds_.end() && held_[static_cast<std::size_t>(k)];
  const bool expects = it == rounds_.end() ? !over && strategy_->communicates(comm_[i], k)
                                           : std::binary_search(it->second.expected.begin(),
                                                                it->second.expected.end(), i);
  if (!expects) {
    // Possible only after a reply lost or come too late left the agent with a stale interval:
    // answer with its own parameters and its current interval, so it resynchronises.
    ++counters_.late_updates;
    std::vector<const Params*> held;  // what an omniscient adversary sees
    for (int j = 0; j < num_agents() && p->deferred; ++j)
      if (j != i && !is_adversary(j) && latest_[j]) held.push_back(&latest_[j]->theta);
    if (server_) {
      gradient_answer(i, k, p, false);
      return;
    }
    reply(i, k, fill(i, p, held)->theta, SmoothingWeights{1.0, 0.0, 1});
    return;
  }
  if (it == rounds_.end()) {
    const bool all = all_expected(k);
    const bool cross_eval = strategy_->cross_evaluates(k, all) ||
                            (cfg_.eval_every > 0 && all && k % cfg_.eval_every == 0);
    if (cfg_.rounds == RoundMode::kAsync && !cross_eval) {
      answer_async(i, k, p);
      return;
    }
    held_[static_cast<std::size_t>(k)] = true;
    Round r;
    r.k = k;
    // Not waited for: an agent already past round k (its update of k came and was answered, or it
    // skipped k; one still in flight out of order is answered as late).
    for (int j : expected(k))
      if (j == i || arrived_round_[j] < k) r.expected.push_back(j);
    r.opened = sim_.now();
    r.cross_eval = cross_eval;
    it = rounds_.emplace(k, std::move(r)).first;
    Round& nr = it->second;
    if (nr.cross_eval && (cfg_.barrier_timeout > 0 || cfg_.barrier_derived)) {
      std::vector<int> waiting;  // every expected agent but this one, whose update is here
      for (int j : nr.expected)
        if (j != i) waiting.push_back(j);
      const Time end = cfg_.barrier_timeout > 0 ? add_time(sim_.now(), cfg_.barrier_timeout)
                                                : update_barrier_end(k, waiting);
      nr.deadline_event = at(end, [this, k] {
        if (!rounds_.at(k).closing) stop_taking(k);
      });
    }
  }
  Round& r = it->second;
  if (r.closing) {  // deadline: the round closed without it
    ++counters_.late_updates;
    answer_late(i, r, p);
    return;
  }
  // A deadline round's clock starts at its first update that can enter the aggregate: an excluded
  // agent's update (flagged, response exclude) is held but does not open the round, so a fast
  // flagged adversary cannot start every round's deadline before the honest agents are done.
  if (cfg_.rounds == RoundMode::kDeadline && !r.cross_eval && !r.deadline_started &&
      !response_.excluded(i)) {
    r.deadline_started = true;
    r.opened = sim_.now();
    r.deadline_event = after(cfg_.deadline, [this, k] {
      if (!rounds_.at(k).closing) stop_taking(k);
    });
  }
  r.got[i] = p;
  if (r.got.size() == r.expected.size()) {
    sim_.cancel(r.deadline_event);
    stop_taking(k);
  }
}

void Federation::skipped(int i, long previous, long k) {
  // Agent i sent nothing between rounds `previous` and k (it went on with an interval the server
  // had changed, say after a reply that came too late): an open round among them that expects
  // it waits for it no longer, and closes if it has every other update.
  std::vector<long> complete;
  for (auto it = rounds_.upper_bound(previous); it != rounds_.end() && it->first < k; ++it) {
    Round& r = it->second;
    if (r.closing || r.got.count(i) != 0) continue;
    const auto at = std::lower_bound(r.expected.begin(), r.expected.end(), i);
    if (at == r.expected.end() || *at != i) continue;
    r.expected.erase(at);
    if (r.got.size() == r.expected.size()) complete.push_back(it->first);
  }
  for (long c : complete) {
    sim_.cancel(rounds_.at(c).deadline_event);
    stop_taking(c);
  }
}

std::vector<const Params*> Federation::honest_updates(const std::map<int, Body>& got) const {
  std::vector<const Params*> out;
  for (const auto& [id, p] : got)
    if (!is_adversary(id)) out.push_back(&p->theta);
  return out;
}

Federation::Body Federation::fill(int i, Body p, const std::vector<const Params*>& honest) {
  if (!p->deferred) return p;
  Agent& a = *agents_[i];
  std::optional<HonestView> view;
  if (!honest.empty()) view = honest_view(honest);
  auto q = std::make_shared<MessageBody>(*p);
  q->deferred = false;
  q->theta = a.attack->share(attack_input(a, view ? &*view : nullptr));
  a.last_sent = q->theta;
  latest_[i] = q;
  return q;
}

void Federation::stop_taking(long k) {
  Round& r = rounds_.at(k);
  r.closing = true;
  const std::vector<const Params*> honest = honest_updates(r.got);
  for (auto& [id, p] : r.got) p = fill(id, p, honest);
  after(cfg_.aggregation_time, [this, k] { close_round(k); });
}

void Federation::note(AggregationKind kind, long k, const AggInputs& inputs,
                      const std::vector<Reply>& out) {
  for (const Reply& rep : out) {
    ++counters_.replies;
    if (rep.fallback) ++counters_.fallback_replies;
  }
  if (aggregation_hook_) aggregation_hook_(AggregationView{kind, k, inputs, out});
}

void Federation::close_round(long k) {
  Round& r = rounds_.at(k);
  r.closed = true;
  // What the server holds of this round. The detector decides first, so that its `exclude`
  // response applies to this round's aggregate already.
  AggInputs seen;
  std::vector<int> participants;
  for (const auto& [id, p] : r.got) {
    seen.push_back(AggInput{id, &p->theta});
    participants.push_back(id);
  }
  detect_updates(k, seen, participants);
  AggInputs inputs;
  std::vector<int> targets, shut_out;
  for (const AggInput& x : seen) {
    if (response_.excluded(x.agent)) {
      shut_out.push_back(x.agent);
    } else {
      inputs.push_back(x);
      targets.push_back(x.agent);
    }
  }
  if (strategy_->mixes_stale(k)) {
    for (int j = 0; j < num_agents(); ++j)
      if (r.got.count(j) == 0 && latest_[j] && latest_[j]->has_theta && !response_.excluded(j))
        inputs.push_back(AggInput{j, &latest_[j]->theta});
  }
  r.log_index = round_log_.size();
  if (server_) {
    gradient_round(k, r, inputs);
    return;
  }
  if (!strategy_->aggregates(k)) {
    // No aggregation (ComA's pre-train): only cross-evaluation of the shared policies.
    r.weights = SmoothingWeights{1.0, 0.0, 1};
    round_log_.push_back(RoundRecord{k, 0, 1.0, r.opened, sim_.now(), true});
  } else {
    r.weights = inputs.empty() ? SmoothingWeights{1.0, 0.0, 1} : weights(k, inputs.size());
    if (!targets.empty()) {
      std::vector<Reply> out = aggregator_->replies(inputs, r.weights, targets);
      note(AggregationKind::kRound, k, inputs, out);
      for (Reply& rep : out) r.pending[rep.agent] = std::move(rep);
    }
    // A flagged agent's reply: its own update mixed with the others', which never see it.
    for (int j : shut_out) {
      AggInputs with = inputs;
      with.push_back(AggInput{j, &r.got.at(j)->theta});
      std::vector<Reply> out = aggregator_->replies(with, weights(k, with.size()), {j});
      note(AggregationKind::kExcluded, k, with, out);
      r.pending[j] = std::move(out.front());
    }
    round_log_.push_back(RoundRecord{k, static_cast<int>(inputs.size()), r.weights.alpha, r.opened,
                                     sim_.now(), r.cross_eval});
  }
  sim_.trace().record(sim_.now(), k_round_, -1, k, r.weights.m);
  if (!r.cross_eval) {
    finish_round(k);
    return;
  }
  evaluate(k);
}

void Federation::evaluate(long k) {
  // Cross-evaluation: each agent whose update arrived runs another one's policy, through a
  // derangement of them (all n unless the barrier timed out), in its own environment.
  Round& r = rounds_.at(k);
  std::vector<int> pool;
  for (const auto& [id, p] : r.got) pool.push_back(id);
  if (pool.size() < 2) {
    complete_evaluation(k);
    return;
  }
  ++counters_.cross_evals;
  const std::vector<int> perm = random_derangement(static_cast<int>(pool.size()), rng_server_);
  r.eval_expected = pool.size();
  for (std::size_t t = 0; t < pool.size(); ++t) {
    const int target = pool[static_cast<std::size_t>(perm[t])];
    auto req = std::make_shared<MessageBody>();
    req->has_theta = true;
    req->theta = r.got.at(target)->theta;
    req->target = target;
    send(kServerNode, pool[t], kEvalRequest, k, std::move(req));
  }
  if (cfg_.barrier_timeout > 0 || cfg_.barrier_derived) {
    // Beyond the longest an evaluation can take, so that none is cut off for being slow.
    Time end = 0;
    if (cfg_.barrier_timeout > 0) {
      Time span = 0;
      for (const auto& a : agents_) span = std::max(span, a->step_time);
      span *= static_cast<Time>(cfg_.max_steps) * std::max(1, cfg_.coma().eval_episodes);
      end = add_time(sim_.now(), cfg_.barrier_timeout + span);
    } else {
      end = eval_barrier_end(pool);
    }
    r.eval_timer = at(end, [this, k] {
      const auto it = rounds_.find(k);
      if (it != rounds_.end() && !it->second.evaluated) complete_evaluation(k);
    });
  }
}

Time Federation::update_barrier_end(long k, const std::vector<int>& waiting) const {
  // What settles whether agent j takes part in round k is its first update of a round >= k (one
  // beyond k shows it skipped k: skipped()). With an interval of at most c (the largest it was
  // ever told), that update is of a round < k + c, and it leaves the agent after the episodes
  // from its latest update (round arrived_round_[j], arrived at arrived_at_[j]; none: from time
  // 0) to that round, each at most max_steps steps per trajectory of its batch plus its update
  // on its device, paused while it is offline, with a wait of at most reply_timeout after every
  // one; then the network's worst delivery. (An agent that finishes sends kDone instead.)
  const std::uint64_t bytes = wire_bytes(static_cast<std::uint64_t>(initial_.size()));
  Time end = sim_.now();
  for (int j : waiting) {
    const Agent& a = *agents_[j];
    const long last = std::min<long>(cfg_.episodes, k + std::max(1, told_max_[j]) - 1);
    const long episodes = last - arrived_round_[j];
    if (episodes <= 0) continue;
    const int batch = std::max(1, server_ ? a.batch : a.learner.config().batch);
    const Time work = add_time(
        a.update_time, mul_time(a.step_time, static_cast<std::int64_t>(cfg_.max_steps) * batch));
    const bool sent = arrived_round_[j] > 0;
    Time t = sent ? add_time(arrived_at_[j], cfg_.reply_timeout) : 0;
    if (cfg_.availability.empty()) {
      t = add_time(t,
                   add_time(mul_time(work, episodes), mul_time(cfg_.reply_timeout, episodes - 1)));
    } else {
      for (long e = 0; e < episodes; ++e) {
        if (e > 0) t = add_time(t, cfg_.reply_timeout);
        t = cfg_.availability.finish(j, t, work);
      }
    }
    t = add_time(t, net_.worst_delivery(j, true, bytes));
    end = std::max(end, t);
  }
  return add_time(end, 1);  // after an update arriving at the bound itself (events at one date
                            // run in the order they were scheduled)
}

Time Federation::eval_barrier_end(const std::vector<int>& evaluators) const {
  // The request travels down, the evaluator runs eval_episodes episodes of at most max_steps steps
  // (paused while offline), and its one-value report travels up.
  const std::uint64_t request = wire_bytes(static_cast<std::uint64_t>(initial_.size()));
  const std::uint64_t report = wire_bytes(1);
  const std::int64_t steps =
      static_cast<std::int64_t>(cfg_.max_steps) * std::max(1, cfg_.coma().eval_episodes);
  Time end = sim_.now();
  for (int e : evaluators) {
    Time t = add_time(sim_.now(), net_.worst_delivery(e, false, request));
    t = cfg_.availability.finish(e, t, mul_time(agents_[e]->step_time, steps));
    end = std::max(end, add_time(t, net_.worst_delivery(e, true, report)));
  }
  return add_time(end, 1);  // after a report arriving at the bound itself
}

void Federation::on_eval_result(const Message& m) {
  const auto& p = *std::static_pointer_cast<const MessageBody>(m.payload);
  const auto it = rounds_.find(m.round);
  if (it == rounds_.end() || it->second.evaluated) return;  // after the barrier's timeout
  Round& r = it->second;
  r.results[p.target] = EvalReport{p.target, m.src, p.reward};
  if (r.results.size() < r.eval_expected) return;
  sim_.cancel(r.eval_timer);
  complete_evaluation(r.k);
}

void Federation::complete_evaluation(long k) {
  Round& r = rounds_.at(k);
  r.evaluated = true;
  std::vector<bool> evaluated(agents_.size(), false);
  std::vector<EvalReport> reports;
  for (const auto& [j, e] : r.results) {
    rewards_[j].push_back(e.reward);
    evaluated[j] = true;
    reports.push_back(e);
  }
  for (int j : r.expected) counters_.unevaluated += evaluated[j] ? 0 : 1;
  if (detector_ && detector_->uses_reports()) decide(k, detector_->see_reports(reports));
  const std::vector<int> decided = strategy_->on_evaluations(k, rewards_, evaluated, comm_);
  all_expected_.clear();               // the intervals may have changed
  if (!detector_) decide(k, decided);  // ComA's Alg. 3 is the detector
  finish_round(k);
}

void Federation::detect_updates(long k, const AggInputs& view, const std::vector<int>& fresh) {
  if (detector_ && detector_->uses_updates()) decide(k, detector_->see_updates(view, fresh));
}

void Federation::decide(long k, const std::vector<int>& agents) {
  if (response_.decide(sim_.now(), k, agents, comm_)) all_expected_.clear();
}

void Federation::sample_consensus(long k) {
  std::vector<const Params*> honest;
  for (const auto& a : agents_)
    if (a->attack == nullptr) honest.push_back(&a->policy->params());
  if (honest.empty() || honest.front()->size() == 0) return;
  Params mean = ordered_sum(honest, honest.front()->size(), sim_.pool());
  mean /= static_cast<double>(honest.size());
  const double mu = mean.mean();
  consensus_.push_back(
      ConsensusSample{k, sim_.now(), mean.norm(), std::sqrt((mean.array() - mu).square().mean())});
}

void Federation::finish_round(long k) {
  Round& r = rounds_.at(k);
  round_log_[r.log_index].closed = sim_.now();
  sample_consensus(k);
  for (const auto& [id, p] : r.got) {
    auto it = r.pending.find(id);
    if (it != r.pending.end())
      reply(id, k, std::move(it->second.theta), it->second.weights);
    else
      reply(id, k, std::nullopt, r.weights);
    ++r.answered;
  }
  r.pending.clear();
  if (r.answered >= static_cast<int>(r.expected.size())) rounds_.erase(k);
}

void Federation::answer_late(int i, Round& r, Body p) {
  if (p->deferred) p = fill(i, std::move(p), honest_updates(r.got));
  AggInputs seen;
  for (const auto& [id, q] : r.got) seen.push_back(AggInput{id, &q->theta});
  seen.push_back(AggInput{i, &p->theta});
  detect_updates(r.k, seen, {i});
  if (server_) {  // a late gradient is not used: the agent gets the current theta
    gradient_answer(i, r.k, p, false);
  } else {
    AggInputs inputs;
    for (const AggInput& x : seen)
      if (x.agent == i || !response_.excluded(x.agent)) inputs.push_back(x);
    const SmoothingWeights w = weights(r.k, inputs.size());
    std::vector<Reply> out = aggregator_->replies(inputs, w, {i});
    note(AggregationKind::kLate, r.k, inputs, out);
    reply(i, r.k, std::move(out.front().theta), out.front().weights);
  }
  const long k = r.k;
  if (++r.answered >= static_cast<int>(r.expected.size()) && r.closed && r.pending.empty())
    rounds_.erase(k);
}

void Federation::answer_async(int i, long k, Body p) {
  std::vector<const Params*> held;  // the latest honest parameters the server holds
  for (int j = 0; j < num_agents(); ++j)
    if (j != i && !is_adversary(j) && latest_[j] && latest_[j]->has_theta)
      held.push_back(&latest_[j]->theta);
  p = fill(i, std::move(p), held);
  AggInputs seen;  // everything the server holds
  for (int j = 0; j < num_agents(); ++j) {
    if (j == i) {
      seen.push_back(AggInput{i, &p->theta});
    } else if (latest_[j] && latest_[j]->has_theta) {
      seen.push_back(AggInput{j, &latest_[j]->theta});
    }
  }
  detect_updates(k, seen, {i});
  if (server_) {  // a gradient strategy: the arriving gradient alone moves theta
    gradient_answer(i, k, p, true);
    return;
  }
  // The others weigh in if they communicate in round k (as under sync rounds: a long interval
  // cuts an agent's weight), or all of them under the strategy's stale option; flagged agents
  // not at all under `exclude`.
  AggInputs inputs;
  for (const AggInput& x : seen)
    if (x.agent == i || (!response_.excluded(x.agent) &&
                         (strategy_->mixes_stale(k) || strategy_->communicates(comm_[x.agent], k))))
      inputs.push_back(x);
  const SmoothingWeights w = weights(k, inputs.size());
  std::vector<Reply> out{aggregator_->reply(inputs, w, i)};
  note(AggregationKind::kAsync, k, inputs, out);
  sim_.trace().record(sim_.now(), k_round_, i, k, w.m);
  round_log_.push_back(RoundRecord{k, w.m, w.alpha, sim_.now(), sim_.now(), false});
  if (i == num_agents() - 1) sample_consensus(k);  // once per round of the last agent
  reply(i, k, std::move(out.front().theta), out.front().weights);
}

SmoothingWeights Federation::weights(long k, std::size_t m) const {
  return smoothing_weights(cfg_.alpha_schedule, k, cfg_.alpha_t, static_cast<int>(m),
                           cfg_.alpha_min);
}

void Federation::reply(int i, long k, std::optional<Params> theta, const SmoothingWeights& w) {
  auto p = std::make_shared<MessageBody>();
  p->has_theta = theta.has_value();
  if (theta) p->theta = std::move(*theta);
  p->weights = w;
  p->comm = comm_[i];
  told_max_[i] = std::max(told_max_[i], comm_[i]);
  if (server_) {
    p->batch = server_->batch;
    p->version = server_->version;
  }
  send(kServerNode, i, kReply, k, std::move(p));
}

}  // namespace fedrl
