// The server's strategy (SPEC sections 2 and 4), a component registered by the name a scenario
// uses (`federation.strategy`; one file each, strategy_<name>.cpp). It decides who communicates
// in round k, which rounds aggregate and which cross-evaluate, the communication intervals, and
// what cross-evaluation reports change (Alg. 2-3). The federation carries the decisions out on
// the clock (messages, barriers, deadlines); the aggregator (aggregator.hpp) computes the replies.
// Round k is every agent's k-th episode.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "engine/registry.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "federation/server_policy.hpp"
#include "federation/strategies/coma_rules.hpp"

namespace fedrl {

// Every strategy's own keys at their defaults (a strategy reads its keys from
// StrategyConfig::params).
const ParamSet& strategy_defaults();

struct StrategyConfig {
  std::string name = "fedrl";
  ComaConfig coma;  // coma: its keys
  // The scenario's values, where a strategy reads the keys it declares (fedpg's fedpg.lr).
  ParamSet params = strategy_defaults();
};

class Strategy {
 public:
  explicit Strategy(StrategyConfig cfg) : cfg_(std::move(cfg)) {}
  virtual ~Strategy() = default;
  const StrategyConfig& config() const { return cfg_; }
  // Every agent's communication interval before the first evaluation.
  virtual int initial_interval() const = 0;
  // Whether an agent with communication interval `interval` sends an update at its episode k.
  virtual bool communicates(int interval, long k) const = 0;
  // Whether round k aggregates (false: the server only collects, e.g. to cross-evaluate).
  virtual bool aggregates(long k) const = 0;
  // Whether round k cross-evaluates the shared policies (a barrier: the server waits for all n);
  // `all_expected`: every agent communicates in round k.
  virtual bool cross_evaluates(long k, bool all_expected) const = 0;
  // Whether round k also aggregates the latest parameters of agents that did not communicate.
  virtual bool mixes_stale(long k) const = 0;
  // A cross-evaluation of round k is complete (its rewards appended to rewards[j], the rewards
  // of agent j's policy; evaluated[j]: j's policy got a report in this one, false where a message
  // was lost): update the intervals. Returns the agents whose flag it decided (increasing id).
  virtual std::vector<int> on_evaluations(long k, const std::vector<std::vector<double>>& rewards,
                                          const std::vector<bool>& evaluated,
                                          std::vector<int>& intervals) const = 0;
  // Whether an agent with communication interval `interval` is flagged (after a decision).
  virtual bool flags(int /*interval*/) const { return false; }
  // Whether the strategy flags agents itself: it is a detector (ComA's Alg. 3 from its
  // cross-evaluations; fedpg_br's filter from the gradients).
  virtual bool flags_agents() const { return false; }
  // Whether it sets the communication intervals itself from cross-evaluations it runs (ComA).
  virtual bool sets_intervals() const { return false; }

  // Gradient strategies (fedpg, fedpg_br): agents sample episodes with the server's policy and
  // send their gradient estimate; the server moves its one policy and replies it to every agent.
  virtual bool gradients() const { return false; }
  // Their server's optimizer's learning rate.
  virtual double server_lr() const { return 0.0; }
  // The episodes each agent samples in the next round (the server's draw; `batch`:
  // learner.batch).
  virtual int next_batch(ServerPolicy& /*server*/, int batch) const { return batch; }
  // A round's server step from its gradients (agent order; the excluded ones left out). The
  // default: R = the aggregator over all of them (scope all; none if fewer than it needs), one
  // optimizer step theta += Adam(R).
  virtual ServerStep step(ServerPolicy& server, const AggInputs& gradients, long k) const;
  // The pre-train phase: its last round (0: none), and the cross-evaluations in it.
  virtual int pretrain_rounds() const { return 0; }
  virtual long pretrain_evaluations() const { return 0; }

 protected:
  StrategyConfig cfg_;
};

// FedRL's round rules, which the gradient strategies share: every agent sends at every episode
// its interval allows (intervals stay 1 unless a detector's interval response raises one), every
// round aggregates, nothing is cross-evaluated or mixed in stale.
class EveryRoundStrategy : public Strategy {
 public:
  using Strategy::Strategy;
  int initial_interval() const override { return 1; }
  bool communicates(int interval, long k) const override { return k % interval == 0; }
  bool aggregates(long) const override { return true; }
  bool cross_evaluates(long, bool) const override { return false; }
  bool mixes_stale(long) const override { return false; }
  std::vector<int> on_evaluations(long, const std::vector<std::vector<double>>&,
                                  const std::vector<bool>&, std::vector<int>&) const override {
    return {};
  }
};

// The gradient strategies (fedpg, fedpg_br): FedRL's rounds, with gradients sent and the server
// stepping with Adam at fedpg.lr.
class GradientStrategy : public EveryRoundStrategy {
 public:
  explicit GradientStrategy(const StrategyConfig& cfg)
      : EveryRoundStrategy(cfg), lr_(cfg.params.get_double("fedpg.lr")) {}
  bool gradients() const override { return true; }
  double server_lr() const override { return lr_; }

 private:
  double lr_;  // fedpg.lr
};

// The registry (the table is in strategy.cpp; each strategy_<name>.cpp defines its factory).
using StrategyEntry = RegistryEntry<Strategy, StrategyConfig>;
const std::vector<StrategyEntry>& strategy_registry();
std::unique_ptr<Strategy> make_strategy(const StrategyConfig& cfg);  // null if unknown
std::vector<std::string> strategy_names();

}  // namespace fedrl
