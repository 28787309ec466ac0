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
  Time step_time = 0, update_time = 0;
  Learner learner;
  Rng rng_train, rng_attack, rng_eval;
  int episode = 0;  // episodes begun
  bool done = false;
  int comm = 1;  // the interval the agent knows
  bool waiting = false;
  long wait_round = 0;
  EventId timeout;
  // The adversary's view of its last exchange.
  bool exchanged = false;
  Params last_sent, last_received;
  SmoothingWeights last_weights;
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
  std::map<int, Reply> pending;   // replies held back during cross-evaluation
  std::map<int, double> results;  // cross-evaluation: policy owner -> reward
  int answered = 0;               // participants and late agents answered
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
}

Federation::~Federation() = default;

bool Federation::is_adversary(int i) const { return agents_[i]->attack != nullptr; }
int Federation::attack_start(int i) const { return agents_[i]->attack_start; }
const Policy& Federation::policy(int i) const { return *agents_[i]->policy; }
Environment& Federation::environment(int i) { return *agents_[i]->env; }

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
  Agent& a = *agents_[i];
  const int k = ++a.episode;
  sim_.trace().record(sim_.now(), k_begin_, i, k);
  const bool atk = attacking(a);
  a.env->set_objective(atk && a.attack->trains() ? a.attack->objective() : Objective::kNormal);
  EpisodeRecord rec{k, i, 0.0, 0, false, 0.0, 0, a.comm};
  Time duration = a.update_time;
  // An attacking adversary that does not train runs no episode; everyone else trains (an
  // attacking adversary with the policy it acts with and on the experience as it rewrites it).
  if (!atk || a.attack->trains()) {
    Trajectory traj;
    const Policy* actor = atk ? a.attack->actor(*a.env) : nullptr;
    const EpisodeOutcome out = run_episode(*a.env, actor != nullptr ? *actor : *a.policy,
                                           a.rng_train, false, cfg_.max_steps, &traj);
    if (atk) a.attack->rewrite(traj);
    a.learner.update(*a.policy, traj);
    rec.total_reward = out.total_reward;
    rec.steps = out.steps;
    rec.win = out.win;
    rec.progress = out.progress;
    duration += a.step_time * out.steps;
  }
  records_.push_back(rec);
  const std::size_t idx = records_.size() - 1;
  if (episode_hook_) episode_hook_(records_.size());
  sim_.schedule_in(duration, [this, i, idx] {
    records_[idx].sim_time = sim_.now();
    end_episode(i);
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
    AttackInput in{initial_,        a.policy->params(), a.exchanged, a.last_sent,
                   a.last_received, a.last_weights,     a.rng_attack};
    payload->theta = a.attack->share(in);
    a.last_sent = payload->theta;
  } else {
    payload->theta = a.policy->params();
    if (a.attack != nullptr) a.last_sent = payload->theta;  // only attacks read it
  }
  a.waiting = true;
  a.wait_round = k;
  if (cfg_.reply_timeout > 0) {
    a.timeout = sim_.schedule_in(cfg_.reply_timeout, [this, i, k] {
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
    const bool cross_eval = strategy_->cross_evaluates(k, all_expected(k));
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
  sim_.schedule_in(cfg_.aggregation_time, [this, k] { close_round(k); });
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
  // An online detector (SPEC 11) belongs here: it sees the closed round (r.got, and when each
  // update arrived) and flags or clears agents; its `exclude` response keeps flagged agents'
  // updates out of `inputs` (they are still replied to).
  AggInputs inputs;
  std::vector<int> participants;
  for (const auto& [id, p] : r.got) {
    inputs.push_back(AggInput{id, &p->theta});
    participants.push_back(id);
  }
  if (strategy_->mixes_stale(k)) {
    for (int j = 0; j < num_agents(); ++j)
      if (r.got.count(j) == 0 && latest_[j] && latest_[j]->has_theta)
        inputs.push_back(AggInput{j, &latest_[j]->theta});
  }
  r.log_index = round_log_.size();
  if (!strategy_->aggregates(k)) {
    // No aggregation (ComA's pre-train): only cross-evaluation of the shared policies.
    r.weights = SmoothingWeights{1.0, 0.0, 1};
    round_log_.push_back(RoundRecord{k, 0, 1.0, r.opened, sim_.now(), true});
  } else {
    r.weights = weights(k, inputs.size());
    std::vector<Reply> out = aggregator_->replies(inputs, r.weights, participants);
    note(AggregationKind::kRound, k, inputs, out);
    for (Reply& rep : out) r.pending[rep.agent] = std::move(rep);
    round_log_.push_back(
        RoundRecord{k, r.weights.m, r.weights.alpha, r.opened, sim_.now(), r.cross_eval});
  }
  sim_.trace().record(sim_.now(), k_round_, -1, k, r.weights.m);
  if (!r.cross_eval) {
    finish_round(k);
    return;
  }
  // Cross-evaluation: agent i evaluates the policy agent perm[i] shared, in its environment.
  ++counters_.cross_evals;
  const std::vector<int> perm = random_derangement(num_agents(), rng_server_);
  for (int i = 0; i < num_agents(); ++i) {
    auto req = std::make_shared<Payload>();
    req->has_theta = true;
    req->theta = r.got.at(perm[i])->theta;
    req->target = perm[i];
    send(kServerNode, i, kEvalRequest, k, std::move(req));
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
  sim_.schedule_in(a.step_time * steps, [this, i, k, res = std::move(res)]() mutable {
    send(i, kServerNode, kEvalResult, k, std::move(res));
  });
}

void Federation::on_eval_result(const Message& m) {
  const auto& p = *std::static_pointer_cast<const Payload>(m.payload);
  Round& r = rounds_.at(m.round);
  r.results[p.target] = p.reward;
  if (static_cast<int>(r.results.size()) < num_agents()) return;
  for (const auto& [j, reward] : r.results) rewards_[j].push_back(reward);
  strategy_->on_evaluations(r.k, rewards_, comm_);
  all_expected_.clear();  // the intervals may have changed
  finish_round(r.k);
}

void Federation::sample_consensus(long k) {
  Params mean;
  int honest = 0;
  for (const auto& a : agents_) {
    if (a->attack != nullptr) continue;
    if (honest++ == 0)
      mean = a->policy->params();
    else
      mean += a->policy->params();
  }
  if (honest == 0 || mean.size() == 0) return;
  mean /= honest;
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
  AggInputs inputs;
  for (const auto& [id, q] : r.got) inputs.push_back(AggInput{id, &q->theta});
  inputs.push_back(AggInput{i, &p->theta});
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
  AggInputs inputs;
  for (int j = 0; j < num_agents(); ++j) {
    if (j == i) {
      inputs.push_back(AggInput{i, &p->theta});
    } else if (latest_[j] && latest_[j]->has_theta) {
      inputs.push_back(AggInput{j, &latest_[j]->theta});
    }
  }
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
  if (!a.waiting || a.wait_round != m.round) return;  // after its timeout: too late
  sim_.cancel(a.timeout);
  a.waiting = false;
  const auto& p = *std::static_pointer_cast<const Payload>(m.payload);
  if (p.has_theta) {
    a.exchanged = true;
    if (a.attack != nullptr) a.last_received = p.theta;  // only attacks read it
    a.last_weights = p.weights;
    // Everyone continues from theta^+, except an OppositeGoal-like adversary that is (about
    // to be) attacking: it keeps training its own parameters.
    const bool keeps_own =
        a.attack != nullptr && a.attack->keeps_own() && a.episode + 1 >= a.attack_start;
    if (!keeps_own) a.policy->params() = p.theta;
  }
  a.comm = p.comm;
  next_or_finish(i);
}

}  // namespace fedrl
