// MT-FedRL on the engine (paper Alg. 1): clients run episodes as timed events, exchange
// parameters with the server through a NetworkModel, and the server replies with the smoothing
// average. The server strategy is plain FedRL; rounds are `sync` (the server waits for every
// update it expects).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "agents/aggregation.hpp"
#include "agents/attack.hpp"
#include "agents/environment.hpp"
#include "agents/learner.hpp"
#include "agents/policy.hpp"
#include "engine/rng.hpp"
#include "engine/time.hpp"

namespace fedrl {

class Simulation;
class NetworkModel;
struct Message;

struct FederationConfig {
  std::uint64_t seed = 1;
  int episodes = 1000;
  int max_steps = 100;  // per episode
  std::string alpha_schedule = "linear";
  double alpha_t = 100;  // rounds until alpha reaches 1/m
  Time aggregation_time = 0;
  std::uint64_t header_bytes = 64;
  std::uint64_t bytes_per_value = 4;
  LearnerConfig learner;
};

struct AgentSetup {
  std::unique_ptr<Environment> env;
  std::unique_ptr<Policy> policy;  // holds the initial parameters
  std::unique_ptr<Attack> attack;  // null: honest
  int attack_start = 1;            // first episode at which the adversary attacks
  Time step_time = 0;              // per environment step
  Time update_time = 0;            // per local training update
};

struct EpisodeRecord {
  int episode;
  int agent;
  double total_reward;
  int steps;
  bool win;
  double progress;
  Time sim_time;  // when the episode (and its update) ended
};

struct RoundRecord {
  long round;
  int m;
  double alpha;
  Time opened;  // first update received
  Time closed;  // replies sent
};

class Federation {
 public:
  Federation(Simulation& sim, NetworkModel& net, FederationConfig cfg,
             std::vector<AgentSetup> agents);
  ~Federation();
  Federation(const Federation&) = delete;
  Federation& operator=(const Federation&) = delete;

  // Schedules every agent's first episode at the current time; then run the Simulation.
  void start();
  // True when every agent has finished all its episodes and holds its final parameters.
  bool finished() const;

  int num_agents() const { return static_cast<int>(agents_.size()); }
  bool is_adversary(int i) const;
  const Policy& policy(int i) const;
  Environment& environment(int i);
  const std::vector<EpisodeRecord>& episodes() const { return records_; }
  const std::vector<RoundRecord>& rounds() const { return round_log_; }
  const FederationConfig& config() const { return cfg_; }
  // Parameters agent i holds now (honest: its last theta^+).
  const Params& params(int i) const { return policy(i).params(); }

 private:
  struct Agent;
  struct Round;
  void begin_episode(int i);
  void end_episode(int i);
  void on_server_receive(const Message& m);
  void on_agent_receive(int i, const Message& m);
  void close_round(long k);
  void send(int src, int dst, int kind, long round, std::shared_ptr<const void> payload,
            std::uint64_t values);
  bool attacking(const Agent& a) const;
  std::vector<int> expected(long k) const;

  Simulation& sim_;
  NetworkModel& net_;
  FederationConfig cfg_;
  std::vector<std::unique_ptr<Agent>> agents_;
  std::map<long, Round> open_rounds_;
  std::vector<EpisodeRecord> records_;
  std::vector<RoundRecord> round_log_;
  Params initial_;
  std::uint32_t k_begin_, k_end_, k_send_, k_recv_, k_round_;
};

}  // namespace fedrl
