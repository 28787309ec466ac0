#include "agents/federation.hpp"

#include <algorithm>
#include <cmath>

#include "agents/episode.hpp"
#include "engine/check.hpp"
#include "network/network_model.hpp"

namespace fedrl {

namespace {
enum MessageKind : int { kUpdate = 1, kReply = 2, kEvalRequest = 3, kEvalResult = 4 };
}  // namespace

// What travels in a message. Its simulated size is computed from what it carries.
struct Federation::Payload {
  bool has_theta = false;
  bool deferred = false;  // an omniscient adversary's update: theta is filled when it is used
  Params theta;
  SmoothingWeights weights;  // replies: the weights that produced theta
  int comm = 1;              // replies: the agent's communication interval from now on
  int target = -1;           // evaluation: whose policy theta is
  double reward = 0.0;       // evaluation result
};

struct Federation::Agent {
  int id = 0;
  std::unique_ptr<Environment> env;
  std::unique_ptr<Policy> policy;
  std::unique_ptr<Attack> attack;
  int attack_start = 1;
  bool fake_eval = true;
  double fake_eval_reward = -1.0;
  bool estimate_own = false;
  Time step_time = 0, update_time = 0;
  Time attack_sent = -1;  // its first attacking update (-1: none yet)
  long attack_round = 0;
  Learner learner;
  Rng rng_train, rng_attack, rng_eval;
  int episode = 0;  // episodes begun
  bool done = false;
  int comm = 1;         // the interval the agent knows
  long comm_round = 0;  // the round of the reply it learnt it from
  bool waiting = false;
  long wait_round = 0;
  EventId timeout;
  // The adversary's view of its last exchange.
  bool exchanged = false;
  Params last_sent, last_received;
  SmoothingWeights last_weights;
  EpisodeOutcome outcome;  // of the episode begun last (deferred work writes it)
  Params update;           // its parameters for the update message, if has_update
  bool has_update = false;
  Ticket end_ticket;       // the place of its end event
  int begin_comm = 1;      // the interval it knew when it began
  std::size_t record = 0;  // its EpisodeRecord
  explicit Agent(LearnerConfig lc) : learner(std::move(lc)) {}
};

struct Federation::Round {
  long k = 0;
  std::vector<int> expected;
  std::map<int, std::shared_ptr<const Payload>> got;
  Time opened = 0;
  bool closing = false;  // aggregation scheduled
  bool closed = false;   // aggregated; later updates are late
  bool cross_eval = false;
  EventId deadline_event;
  SmoothingWeights weights;
  std::map<int, Reply> pending;       // replies held back during cross-evaluation
  std::map<int, EvalReport> results;  // cross-evaluation: policy owner -> its report
  std::size_t eval_expected = 0;      // reports asked for
  bool evaluated = false;             // the cross-evaluation is complete (or timed out)
  EventId eval_timer;
  int answered = 0;  // participants and late agents answered
  std::size_t log_index = 0;
};

Federation::Federation(Simulation& sim, NetworkModel& net, FederationConfig cfg,
                       std::vector<AgentSetup> setups)
    : sim_(sim),
      net_(net),
      cfg_(std::move(cfg)),
      strategy_(make_strategy(StrategyConfig{cfg_.strategy, cfg_.coma})),
      aggregator_(make_aggregator(cfg_.aggregator)),
      rng_server_(Rng::stream(cfg_.seed, 0, "server")) {
  FEDRL_CHECK(setups.size() >= 2);
  FEDRL_CHECK(strategy_ != nullptr);
  FEDRL_CHECK(aggregator_ != nullptr);
  aggregator_->set_pool(sim_.pool());  // the simulation's workers are set before it is built
  if (cfg_.detector.name != "none") {
    cfg_.detector.n_agents = static_cast<int>(setups.size());
    detector_ = make_detector(cfg_.detector);
    FEDRL_CHECK(detector_ != nullptr);
  }
  FEDRL_CHECK(cfg_.response == "exclude" || cfg_.response == "interval");
  respond_interval_ = detector_ != nullptr && cfg_.response == "interval";
  FEDRL_CHECK(cfg_.rounds == "sync" || cfg_.rounds == "deadline" || cfg_.rounds == "async");
  const int n = static_cast<int>(setups.size());
  const int initial_comm = strategy_->initial_interval();
  for (int i = 0; i < n; ++i) {
    auto a = std::make_unique<Agent>(cfg_.learner);
    AgentSetup& s = setups[i];
    a->id = i;
    a->env = std::move(s.env);
    a->policy = std::move(s.policy);
    a->attack = std::move(s.attack);
    a->attack_start = s.attack_start;
    a->fake_eval = s.fake_eval;
    a->fake_eval_reward = s.fake_eval_reward;
    a->estimate_own = s.estimate_own;
    a->step_time = s.step_time;
    a->update_time = s.update_time;
    a->rng_train = Rng::stream(cfg_.seed, i, "episodes");
    a->rng_attack = Rng::stream(cfg_.seed, i, "attack");
    a->rng_eval = Rng::stream(cfg_.seed, i, "crosseval");
    a->comm = initial_comm;
    agents_.push_back(std::move(a));
  }
  latest_.resize(n);
  // Every agent records each of its episodes: reserved once, so the log never moves.
  records_.reserve(static_cast<std::size_t>(n) * static_cast<std::size_t>(cfg_.episodes));
  comm_.assign(n, initial_comm);
  rewards_.resize(n);
  flag_state_.assign(n, 0);
  initial_ = agents_.front()->policy->params();
  for (const auto& a : agents_) FEDRL_CHECK_EQ(a->policy->num_params(), initial_.size());
  TraceSink& t = sim_.trace();
  k_begin_ = t.kind("episode_begin");
  k_end_ = t.kind("episode_end");
  k_send_ = t.kind("send");
  k_recv_ = t.kind("receive");
  k_round_ = t.kind("aggregate");
  k_eval_ = t.kind("cross_eval");
  k_lost_ = t.kind("lost");
  k_timeout_ = t.kind("reply_timeout");
  k_flag_ = t.kind("flag");
}

Federation::~Federation() = default;

bool Federation::is_adversary(int i) const { return agents_[i]->attack != nullptr; }
int Federation::attack_start(int i) const { return agents_[i]->attack_start; }
const Policy& Federation::policy(int i) const { return *agents_[i]->policy; }
Environment& Federation::environment(int i) { return *agents_[i]->env; }
std::optional<Time> Federation::attack_sent(int i) const {
  const Time t = agents_[i]->attack_sent;
  return t < 0 ? std::nullopt : std::optional<Time>(t);
}
long Federation::attack_round(int i) const { return agents_[i]->attack_round; }

bool Federation::finished() const {
  return std::all_of(agents_.begin(), agents_.end(), [](const auto& a) { return a->done; });
}

bool Federation::attacking(const Agent& a) const {
  return a.attack != nullptr && a.episode >= a.attack_start;
}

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

void Federation::start() {
  for (int i = 0; i < num_agents(); ++i) sim_.schedule_in(0, [this, i] { begin_episode(i); });
}

void Federation::begin_episode(int i) {
  const Time online = cfg_.availability.online_at(i, sim_.now());
  if (online > sim_.now()) {  // offline: the episode begins when the agent is back
    sim_.schedule_at(online, [this, i] { begin_episode(i); });
    return;
  }
  Agent& a = *agents_[i];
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
  const bool trains = !atk || atk_trains || (a.estimate_own && !a.exchanged);
  a.outcome = EpisodeOutcome{};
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
        thread_local Trajectory traj;
        thread_local std::vector<double> probs;
        traj.clear();
        probs.clear();
        const Policy* actor = atk_trains ? ag.attack->actor(*ag.env) : nullptr;
        std::vector<double>* acted = atk_trains ? nullptr : &probs;
        ag.outcome = run_episode(*ag.env, actor != nullptr ? *actor : *ag.policy, ag.rng_train,
                                 false, cfg_.max_steps, &traj, acted);
        if (atk_trains) ag.attack->rewrite(traj);
        ag.learner.update(*ag.policy, traj, acted);
      }
      if (prepare) {
        ag.update = ag.policy->params();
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
                                     out.progress, 0, ag.begin_comm});
    ag.record = records_.size() - 1;
    if (episode_hook_) episode_hook_(records_.size());
    const Time duration = ag.update_time + ag.step_time * out.steps;
    sim_.schedule_reserved(ag.end_ticket, cfg_.availability.finish(i, sim_.now(), duration),
                           [this, i] {
                             sim_.complete_deferred();
                             EpisodeRecord& rec = records_[agents_[i]->record];
                             rec.sim_time = sim_.now();
                             // The interval it decides with (a late reply may have set it).
                             rec.interval = agents_[i]->comm;
                             end_episode(i);
                           });
  });
}

void Federation::next_or_finish(int i) {
  Agent& a = *agents_[i];
  if (a.episode >= cfg_.episodes) {
    a.done = true;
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
  auto payload = std::make_shared<Payload>();
  payload->has_theta = true;
  if (attacking(a) && a.attack->omniscient()) {
    payload->deferred = true;  // filled when the server uses it (fill)
  } else if (attacking(a)) {
    AttackInput in{initial_,       a.policy->params(), a.exchanged, a.last_sent,   a.last_received,
                   a.last_weights, a.rng_attack,       nullptr,     a.estimate_own};
    payload->theta = a.attack->share(in);
    a.last_sent = payload->theta;
  } else if (a.has_update) {  // copied by the episode's deferred work (begin_episode)
    payload->theta.swap(a.update);
    a.has_update = false;
  } else {
    payload->theta = a.policy->params();
    if (a.attack != nullptr) a.last_sent = payload->theta;  // only attacks read it
  }
  if (attacking(a) && a.attack_sent < 0) {
    a.attack_sent = sim_.now();
    a.attack_round = k;
  }
  a.waiting = true;
  a.wait_round = k;
  if (cfg_.reply_timeout > 0) {
    a.timeout = sim_.schedule_in(cfg_.reply_timeout, [this, i, k] {
      sim_.complete_deferred();
      Agent& ag = *agents_[i];
      if (!ag.waiting || ag.wait_round != k) return;
      ag.waiting = false;
      ++counters_.reply_timeouts;
      sim_.trace().record(sim_.now(), k_timeout_, i, k);
      next_or_finish(i);  // goes on with its own parameters
    });
  }
  send(i, kServerNode, kUpdate, k, std::move(payload));
}

void Federation::send(int src, int dst, int kind, long round,
                      std::shared_ptr<const Payload> payload) {
  Message m;
  m.src = src;
  m.dst = dst;
  m.kind = kind;
  m.round = round;
  const std::uint64_t values =
      payload->has_theta
          ? static_cast<std::uint64_t>(payload->deferred ? initial_.size() : payload->theta.size())
          : (kind == kEvalResult ? 1 : 0);
  m.wire_bytes = values * cfg_.bytes_per_value + cfg_.header_bytes;
  m.payload = std::move(payload);
  sim_.trace().record(sim_.now(), k_send_, src, dst, static_cast<std::int64_t>(m.wire_bytes));
  net_.send(
      sim_, std::move(m), [this](const Message& msg) { on_message(msg); },
      [this](const Message& msg) {
        sim_.trace().record(sim_.now(), k_lost_, msg.src, msg.dst, msg.kind);
      });
}

void Federation::on_message(const Message& m) {
  // Every handler but a reply's (which touches only its agent, never one with an episode in
  // progress) and an episode's beginning may read what deferred episodes change: they complete
  // first (Simulation::defer), so that runs do not depend on the deferral.
  if (m.kind != kReply) sim_.complete_deferred();
  sim_.trace().record(sim_.now(), k_recv_, m.dst, m.src, m.kind);
  switch (m.kind) {
    case kUpdate:
      on_update(m);
      break;
    case kEvalResult:
      on_eval_result(m);
      break;
    case kEvalRequest:
      on_eval_request(m.dst, m);
      break;
    case kReply:
      on_reply(m.dst, m);
      break;
    default:
      FEDRL_CHECK(false && "unknown message kind");
  }
}

void Federation::on_update(const Message& m) {
  const int i = m.src;
  const long k = m.round;
  auto p = std::static_pointer_cast<const Payload>(m.payload);
  if (!p->deferred) latest_[i] = p;
  auto it = rounds_.find(k);
  // Whether round k expects agent i (a round's expected list is in agent order).
  const bool expects = it == rounds_.end() ? strategy_->communicates(comm_[i], k)
                                           : std::binary_search(it->second.expected.begin(),
                                                                it->second.expected.end(), i);
  if (!expects) {
    // Possible only after a lost reply left the agent with a stale interval (lossy transport):
    // answer with its own parameters and its current interval, so it resynchronises.
    ++counters_.late_updates;
    std::vector<const Params*> held;  // what an omniscient adversary sees
    for (int j = 0; j < num_agents() && p->deferred; ++j)
      if (j != i && !is_adversary(j) && latest_[j]) held.push_back(&latest_[j]->theta);
    reply(i, k, fill(i, p, held)->theta, SmoothingWeights{1.0, 0.0, 1});
    return;
  }
  if (it == rounds_.end()) {
    const bool all = all_expected(k);
    const bool cross_eval = strategy_->cross_evaluates(k, all) ||
                            (cfg_.eval_every > 0 && all && k % cfg_.eval_every == 0);
    if (cfg_.rounds == "async" && !cross_eval) {
      answer_async(i, k, p);
      return;
    }
    Round r;
    r.k = k;
    r.expected = expected(k);
    r.opened = sim_.now();
    r.cross_eval = cross_eval;
    it = rounds_.emplace(k, std::move(r)).first;
    Round& nr = it->second;
    if (cfg_.rounds == "deadline" && !nr.cross_eval) {
      nr.deadline_event = sim_.schedule_in(cfg_.deadline, [this, k] {
        sim_.complete_deferred();
        if (!rounds_.at(k).closing) stop_taking(k);
      });
    } else if (nr.cross_eval && cfg_.barrier_timeout > 0) {
      nr.deadline_event = sim_.schedule_in(cfg_.barrier_timeout, [this, k] {
        sim_.complete_deferred();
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
  r.got[i] = p;
  if (r.got.size() == r.expected.size()) {
    sim_.cancel(r.deadline_event);
    stop_taking(k);
  }
}

std::vector<const Params*> Federation::honest_updates(
    const std::map<int, std::shared_ptr<const Payload>>& got) const {
  std::vector<const Params*> out;
  for (const auto& [id, p] : got)
    if (!is_adversary(id)) out.push_back(&p->theta);
  return out;
}

std::shared_ptr<const Federation::Payload> Federation::fill(
    int i, std::shared_ptr<const Payload> p, const std::vector<const Params*>& honest) {
  if (!p->deferred) return p;
  Agent& a = *agents_[i];
  std::optional<HonestView> view;
  if (!honest.empty()) view = honest_view(honest);
  const AttackInput in{initial_,        a.policy->params(), a.exchanged,  a.last_sent,
                       a.last_received, a.last_weights,     a.rng_attack, view ? &*view : nullptr};
  auto q = std::make_shared<Payload>(*p);
  q->deferred = false;
  q->theta = a.attack->share(in);
  a.last_sent = q->theta;
  latest_[i] = q;
  return q;
}

void Federation::stop_taking(long k) {
  Round& r = rounds_.at(k);
  r.closing = true;
  const std::vector<const Params*> honest = honest_updates(r.got);
  for (auto& [id, p] : r.got) p = fill(id, p, honest);
  sim_.schedule_in(cfg_.aggregation_time, [this, k] {
    sim_.complete_deferred();
    close_round(k);
  });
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
    if (excluded(x.agent)) {
      shut_out.push_back(x.agent);
    } else {
      inputs.push_back(x);
      targets.push_back(x.agent);
    }
  }
  if (strategy_->mixes_stale(k)) {
    for (int j = 0; j < num_agents(); ++j)
      if (r.got.count(j) == 0 && latest_[j] && latest_[j]->has_theta && !excluded(j))
        inputs.push_back(AggInput{j, &latest_[j]->theta});
  }
  r.log_index = round_log_.size();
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
    auto req = std::make_shared<Payload>();
    req->has_theta = true;
    req->theta = r.got.at(target)->theta;
    req->target = target;
    send(kServerNode, pool[t], kEvalRequest, k, std::move(req));
  }
  if (cfg_.barrier_timeout > 0) {
    // Beyond the longest an evaluation can take, so that none is cut off for being slow.
    Time span = 0;
    for (const auto& a : agents_) span = std::max(span, a->step_time);
    span *= static_cast<Time>(cfg_.max_steps) * std::max(1, cfg_.coma.eval_episodes);
    r.eval_timer = sim_.schedule_in(cfg_.barrier_timeout + span, [this, k] {
      sim_.complete_deferred();
      const auto it = rounds_.find(k);
      if (it != rounds_.end() && !it->second.evaluated) complete_evaluation(k);
    });
  }
}

void Federation::on_eval_request(int i, const Message& m) {
  Agent& a = *agents_[i];
  const auto& p = *std::static_pointer_cast<const Payload>(m.payload);
  auto policy = a.policy->clone();
  policy->params() = p.theta;
  auto env = a.env->clone();
  env->set_objective(Objective::kNormal);
  double total = 0.0;
  long steps = 0;
  const int episodes = std::max(1, cfg_.coma.eval_episodes);
  for (int e = 0; e < episodes; ++e) {
    const EpisodeOutcome o =
        run_episode(*env, *policy, a.rng_eval, cfg_.coma.eval_greedy, cfg_.max_steps, nullptr);
    total += o.total_reward;
    steps += o.steps;
  }
  auto res = std::make_shared<Payload>();
  res->target = p.target;
  // The secondary attack: an attacking adversary reports a fake reward.
  res->reward = attacking(a) && a.fake_eval ? a.fake_eval_reward : total / episodes;
  sim_.trace().record(sim_.now(), k_eval_, i, p.target, steps);
  const long k = m.round;
  const Time done = cfg_.availability.finish(i, sim_.now(), mul_time(a.step_time, steps));
  sim_.schedule_at(done, [this, i, k, res = std::move(res)]() mutable {
    sim_.complete_deferred();
    send(i, kServerNode, kEvalResult, k, std::move(res));
  });
}

void Federation::on_eval_result(const Message& m) {
  const auto& p = *std::static_pointer_cast<const Payload>(m.payload);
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
  for (int j : agents) {
    const bool f = detector_ ? detector_->flagged(j) : strategy_->flags(comm_[j]);
    decisions_.push_back(DetectionDecision{sim_.now(), k, j, f});
    char& state = flag_state_[static_cast<std::size_t>(j)];
    if (detector_ && f != (state != 0)) sim_.trace().record(sim_.now(), k_flag_, j, k, f ? 1 : 0);
    state = f ? 1 : 0;
    if (respond_interval_) {
      // ComA-like: a newly flagged agent gets high_comm, then doubles at each update of its that
      // is still flagged; cleared, it returns to low_comm.
      int& c = comm_[static_cast<std::size_t>(j)];
      c = !f ? cfg_.coma.low_comm : c == cfg_.coma.low_comm ? cfg_.coma.high_comm : 2 * c;
      all_expected_.clear();
    }
  }
}

bool Federation::excluded(int j) const {
  return detector_ != nullptr && !respond_interval_ && flagged(j);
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

void Federation::answer_late(int i, Round& r, std::shared_ptr<const Payload> p) {
  if (p->deferred) p = fill(i, std::move(p), honest_updates(r.got));
  AggInputs seen;
  for (const auto& [id, q] : r.got) seen.push_back(AggInput{id, &q->theta});
  seen.push_back(AggInput{i, &p->theta});
  detect_updates(r.k, seen, {i});
  AggInputs inputs;
  for (const AggInput& x : seen)
    if (x.agent == i || !excluded(x.agent)) inputs.push_back(x);
  const SmoothingWeights w = weights(r.k, inputs.size());
  std::vector<Reply> out = aggregator_->replies(inputs, w, {i});
  note(AggregationKind::kLate, r.k, inputs, out);
  reply(i, r.k, std::move(out.front().theta), out.front().weights);
  const long k = r.k;
  if (++r.answered >= static_cast<int>(r.expected.size()) && r.closed && r.pending.empty())
    rounds_.erase(k);
}

void Federation::answer_async(int i, long k, std::shared_ptr<const Payload> p) {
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
  // The others weigh in if they communicate in round k (as under sync rounds: a long interval
  // cuts an agent's weight), or all of them under the strategy's stale option; flagged agents
  // not at all under `exclude`.
  AggInputs inputs;
  for (const AggInput& x : seen)
    if (x.agent == i || (!excluded(x.agent) &&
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
  auto p = std::make_shared<Payload>();
  p->has_theta = theta.has_value();
  if (theta) p->theta = std::move(*theta);
  p->weights = w;
  p->comm = comm_[i];
  send(kServerNode, i, kReply, k, std::move(p));
}

void Federation::on_reply(int i, const Message& m) {
  Agent& a = *agents_[i];
  const auto& p = *std::static_pointer_cast<const Payload>(m.payload);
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
    if (!keeps_own) {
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
  next_or_finish(i);
}

}  // namespace fedrl
