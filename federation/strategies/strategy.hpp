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
#include "federation/strategies/coma_rules.hpp"

namespace fedrl {

struct StrategyConfig {
  std::string name = "fedrl";
  ComaConfig coma;  // coma: its keys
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
  // Whether the strategy cross-evaluates on its own and flags agents from the reports (ComA's
  // Alg. 3): it is a detector, and it sets the intervals itself.
  virtual bool flags_agents() const { return false; }
  // The pre-train phase: its last round (0: none), and the cross-evaluations in it.
  virtual int pretrain_rounds() const { return 0; }
  virtual long pretrain_evaluations() const { return 0; }

 protected:
  StrategyConfig cfg_;
};

// The registry (the table is in strategy.cpp; each strategy_<name>.cpp defines its factory).
using StrategyEntry = RegistryEntry<Strategy, StrategyConfig>;
const std::vector<StrategyEntry>& strategy_registry();
std::unique_ptr<Strategy> make_strategy(const StrategyConfig& cfg);  // null if unknown
std::vector<std::string> strategy_names();

}  // namespace fedrl
