#include "agents/federation.hpp"

#include <algorithm>

#include "agents/episode.hpp"
#include "engine/check.hpp"
#include "engine/simulation.hpp"
#include "network/network_model.hpp"

namespace fedrl {

namespace {
enum MessageKind : int { kUpdate = 1, kReply = 2 };

// What travels in a message: parameters plus, in replies, the weights that produced them.
struct ParamsPayload {
  Params theta;
  SmoothingWeights weights;
};
}  // namespace

struct Federation::Agent {
  int id = 0;
  std::unique_ptr<Environment> env;
  std::unique_ptr<Policy> policy;
  std::unique_ptr<Attack> attack;
  int attack_start = 1;
  Time step_time = 0, update_time = 0;
  Learner learner;
  Rng rng_train, rng_attack;
  int episode = 0;  // episodes begun
  bool done = false;
  // The adversary's view of its last exchange.
  bool exchanged = false;
  Params last_sent, last_received;
  SmoothingWeights last_weights;
  Agent(LearnerConfig lc) : learner(std::move(lc)) {}
};

struct Federation::Round {
  std::vector<int> expected;
  std::map<int, std::shared_ptr<const ParamsPayload>> received;
  Time opened = 0;
};

Federation::Federation(Simulation& sim, NetworkModel& net, FederationConfig cfg,
                       std::vector<AgentSetup> setups)
    : sim_(sim), net_(net), cfg_(std::move(cfg)) {
  FEDRL_CHECK(setups.size() >= 2);
  for (std::size_t i = 0; i < setups.size(); ++i) {
    auto a = std::make_unique<Agent>(cfg_.learner);
    a->id = static_cast<int>(i);
    a->env = std::move(setups[i].env);
    a->policy = std::move(setups[i].policy);
    a->attack = std::move(setups[i].attack);
    a->attack_start = setups[i].attack_start;
    a->step_time = setups[i].step_time;
    a->update_time = setups[i].update_time;
    a->rng_train = Rng::stream(cfg_.seed, i, "episodes");
    a->rng_attack = Rng::stream(cfg_.seed, i, "attack");
    if (a->attack != nullptr && a->attack->trains()) a->env->set_objective(a->attack->objective());
    agents_.push_back(std::move(a));
  }
  initial_ = agents_.front()->policy->params();
  for (const auto& a : agents_) FEDRL_CHECK_EQ(a->policy->num_params(), initial_.size());
  TraceSink& t = sim_.trace();
  k_begin_ = t.kind("episode_begin");
  k_end_ = t.kind("episode_end");
  k_send_ = t.kind("send");
  k_recv_ = t.kind("receive");
  k_round_ = t.kind("aggregate");
}

Federation::~Federation() = default;

bool Federation::is_adversary(int i) const { return agents_[i]->attack != nullptr; }
const Policy& Federation::policy(int i) const { return *agents_[i]->policy; }
Environment& Federation::environment(int i) { return *agents_[i]->env; }

bool Federation::finished() const {
  return std::all_of(agents_.begin(), agents_.end(), [](const auto& a) { return a->done; });
}

bool Federation::attacking(const Agent& a) const {
  return a.attack != nullptr && a.episode >= a.attack_start;
}

void Federation::start() {
  for (int i = 0; i < num_agents(); ++i) sim_.schedule_in(0, [this, i] { begin_episode(i); });
}

void Federation::begin_episode(int i) {
  Agent& a = *agents_[i];
  const int k = ++a.episode;
  sim_.trace().record(sim_.now(), k_begin_, i, k);
  EpisodeRecord rec{k, i, 0.0, 0, false, 0.0, 0};
  Time duration = a.update_time;
  // An attacking adversary that does not train runs no episode; everyone else trains.
  if (!attacking(a) || a.attack->trains()) {
    Trajectory traj;
    const EpisodeOutcome out =
        run_episode(*a.env, *a.policy, a.rng_train, false, cfg_.max_steps, &traj);
    a.learner.update(*a.policy, traj);
    rec.total_reward = out.total_reward;
    rec.steps = out.steps;
    rec.win = out.win;
    rec.progress = out.progress;
    duration += a.step_time * out.steps;
  }
  records_.push_back(rec);
  const std::size_t idx = records_.size() - 1;
  sim_.schedule_in(duration, [this, i, idx] {
    records_[idx].sim_time = sim_.now();
    end_episode(i);
  });
}

std::vector<int> Federation::expected(long) const {
  std::vector<int> all(agents_.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return all;
}

void Federation::end_episode(int i) {
  Agent& a = *agents_[i];
  const int k = a.episode;
  sim_.trace().record(sim_.now(), k_end_, i, k);
  auto payload = std::make_shared<ParamsPayload>();
  if (attacking(a)) {
    AttackInput in{initial_,        a.policy->params(), a.exchanged, a.last_sent,
                   a.last_received, a.last_weights,     a.rng_attack};
    payload->theta = a.attack->share(in);
  } else {
    payload->theta = a.policy->params();
  }
  a.last_sent = payload->theta;
  send(i, kServerNode, kUpdate, k, payload, static_cast<std::uint64_t>(payload->theta.size()));
}

void Federation::send(int src, int dst, int kind, long round, std::shared_ptr<const void> payload,
                      std::uint64_t values) {
  Message m;
  m.src = src;
  m.dst = dst;
  m.kind = kind;
  m.round = round;
  m.wire_bytes = values * cfg_.bytes_per_value + cfg_.header_bytes;
  m.payload = std::move(payload);
  sim_.trace().record(sim_.now(), k_send_, src, dst, static_cast<std::int64_t>(m.wire_bytes));
  net_.send(
      sim_, std::move(m),
      [this](const Message& msg) {
        sim_.trace().record(sim_.now(), k_recv_, msg.dst, msg.src, msg.kind);
        if (msg.dst == kServerNode)
          on_server_receive(msg);
        else
          on_agent_receive(msg.dst, msg);
      },
      [](const Message&) {
        // The sync FedRL server waits for every update: a transport that gives up on a message
        // cannot be used with it (the scenario validator rejects lossy models without retry).
        FEDRL_CHECK(false && "message lost under sync rounds");
      });
}

void Federation::on_server_receive(const Message& m) {
  FEDRL_CHECK_EQ(m.kind, static_cast<int>(kUpdate));
  auto it = open_rounds_.find(m.round);
  if (it == open_rounds_.end()) {
    Round r;
    r.expected = expected(m.round);
    r.opened = sim_.now();
    it = open_rounds_.emplace(m.round, std::move(r)).first;
  }
  Round& r = it->second;
  FEDRL_CHECK(std::find(r.expected.begin(), r.expected.end(), m.src) != r.expected.end());
  r.received[m.src] = std::static_pointer_cast<const ParamsPayload>(m.payload);
  if (r.received.size() == r.expected.size()) {
    const long k = m.round;
    sim_.schedule_in(cfg_.aggregation_time, [this, k] { close_round(k); });
  }
}

void Federation::close_round(long k) {
  auto it = open_rounds_.find(k);
  FEDRL_CHECK(it != open_rounds_.end());
  Round& r = it->second;
  std::vector<std::pair<int, const Params*>> inputs;
  for (const auto& [id, p] : r.received) inputs.emplace_back(id, &p->theta);
  const SmoothingWeights w =
      smoothing_weights(cfg_.alpha_schedule, k, cfg_.alpha_t, static_cast<int>(inputs.size()));
  sim_.trace().record(sim_.now(), k_round_, -1, k, w.m);
  round_log_.push_back(RoundRecord{k, w.m, w.alpha, r.opened, sim_.now()});
  for (auto& [id, theta] : smoothing_average(std::move(inputs), w)) {
    auto reply = std::make_shared<ParamsPayload>();
    reply->theta = std::move(theta);
    reply->weights = w;
    send(kServerNode, id, kReply, k, reply, static_cast<std::uint64_t>(reply->theta.size()));
  }
  open_rounds_.erase(it);
}

void Federation::on_agent_receive(int i, const Message& m) {
  FEDRL_CHECK_EQ(m.kind, static_cast<int>(kReply));
  Agent& a = *agents_[i];
  const auto& p = *std::static_pointer_cast<const ParamsPayload>(m.payload);
  a.exchanged = true;
  a.last_received = p.theta;
  a.last_weights = p.weights;
  // Everyone continues from theta^+, except an OppositeGoal-like adversary that is (about to
  // be) attacking: it keeps training its own parameters. AdAMInG and Random ignore their policy.
  const bool keeps_own =
      a.attack != nullptr && a.attack->trains() && a.episode + 1 >= a.attack_start;
  if (!keeps_own) a.policy->params() = p.theta;
  if (a.episode >= cfg_.episodes) {
    a.done = true;
    return;
  }
  begin_episode(i);
}

}  // namespace fedrl
