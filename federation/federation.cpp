// The federation's construction, its scheduling rule and its accessors (federation.hpp).
#include "federation/federation.hpp"

#include <algorithm>

#include "engine/check.hpp"
#include "federation/federation_impl.hpp"

namespace fedrl {

Federation::Federation(Simulation& sim, NetworkModel& net, FederationConfig cfg,
                       std::vector<AgentSetup> setups)
    : sim_(sim),
      net_(net),
      cfg_(std::move(cfg)),
      strategy_(make_strategy(cfg_.strategy)),
      aggregator_(make_aggregator(cfg_.aggregator)),
      rng_server_(Rng::stream(cfg_.seed, 0, "server")) {
  FEDRL_CHECK(!setups.empty());
  FEDRL_CHECK(strategy_ != nullptr);
  FEDRL_CHECK(aggregator_ != nullptr);
  aggregator_->set_pool(sim_.pool());  // the simulation's workers are set before it is built
  const int n = static_cast<int>(setups.size());
  if (cfg_.detector.name != "none") {
    cfg_.detector.n_agents = n;
    cfg_.detector.seed = cfg_.seed;
    detector_ = make_detector(cfg_.detector);
    FEDRL_CHECK(detector_ != nullptr);
  }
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
    a->tensors = a->policy->tensor_starts();
    agents_.push_back(std::move(a));
  }
  latest_.resize(n);
  arrived_at_.assign(n, 0);
  arrived_round_.assign(n, 0);
  told_max_.assign(n, initial_comm);
  held_.assign(static_cast<std::size_t>(cfg_.episodes) + 1, false);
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
  response_ =
      Response(cfg_.response, detector_.get(), strategy_.get(), cfg_.coma(), n, &t, t.kind("flag"));
  if (strategy_->gradients()) {
    // The server's policy starts from the agents' initial parameters; its optimizer is Adam at
    // the strategy's rate; its own environment is agent 0's task (fedpg_br samples there).
    LearnerConfig step = cfg_.learner;
    step.optimizer = Optimizer::kAdam;
    step.learning_rate = strategy_->server_lr();
    server_ = std::make_unique<ServerPolicy>(step, cfg_.learner);
    server_->policy = agents_.front()->policy->clone();
    server_->anchor = server_->policy->clone();
    server_->env = agents_.front()->env->clone();
    server_->rng = Rng::stream(cfg_.seed, 0, "server.policy");
    server_->aggregator = aggregator_.get();
    server_->max_steps = cfg_.max_steps;
    server_->step_time = cfg_.server_step_time;
    server_->batch = strategy_->next_batch(*server_, cfg_.learner.batch);
    for (auto& a : agents_) a->batch = server_->batch;
    zeros_ = Params::Zero(initial_.size());
  }
}

Federation::~Federation() = default;

EventId Federation::at(Time t, Simulation::Handler h) {
  return sim_.schedule_at(t, std::move(h), Sync::kCompleteDeferred);
}

EventId Federation::after(Time delay, Simulation::Handler h) {
  return sim_.schedule_in(delay, std::move(h), Sync::kCompleteDeferred);
}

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

void Federation::start() {
  for (int i = 0; i < num_agents(); ++i) sim_.schedule_in(0, [this, i] { begin_episode(i); });
}

}  // namespace fedrl
