// `coma` (ComA-FedRL, paper Alg. 2-3, SPEC 4). Pre-train, rounds 1..wait_train: no aggregation;
// every base_comm rounds all agents communicate and the server cross-evaluates their policies.
// After pre-train, agent i communicates at its rounds k with k % comm[i] == 0; a round in which
// all n communicate cross-evaluates again. UpdateCommInt (Alg. 3, coma_rules.hpp) runs after the
// last pre-train cross-evaluation and after every later one, on the agents whose policy was
// evaluated there (an update or report that missed the barrier decides nothing). An agent is
// flagged while its interval is not low_comm. coma.stale: rounds after pre-train also aggregate the
// latest parameters of the agents that did not communicate. Example (base_comm 8, wait_train 600,
// low_comm 1): rounds 8, 16, ..., 600 cross-evaluate with every agent (intervals first updated at
// 600); at round 604 the agents with interval 1, 2 or 4 send, those with 8 do not.
#include "federation/strategies/strategy.hpp"

namespace fedrl {
namespace {
class ComaStrategy final : public Strategy {
 public:
  explicit ComaStrategy(StrategyConfig cfg)
      : Strategy(std::move(cfg)),
        last_pretrain_eval_((cfg_.coma.wait_train / cfg_.coma.base_comm) * cfg_.coma.base_comm) {}
  int initial_interval() const override { return cfg_.coma.base_comm; }
  bool communicates(int interval, long k) const override {
    return k % (pretrain(k) ? cfg_.coma.base_comm : interval) == 0;
  }
  bool aggregates(long k) const override { return !pretrain(k); }
  bool cross_evaluates(long k, bool all_expected) const override {
    return pretrain(k) || all_expected;
  }
  bool mixes_stale(long k) const override { return cfg_.coma.stale && !pretrain(k); }
  std::vector<int> on_evaluations(long k, const std::vector<std::vector<double>>& rewards,
                                  const std::vector<bool>& evaluated,
                                  std::vector<int>& intervals) const override {
    std::vector<int> decided;
    const bool last_pretrain = k == last_pretrain_eval_;
    if (!last_pretrain && pretrain(k)) return decided;
    // Only the agents whose policy was evaluated in this round are decided (on the mean of their
    // evaluations, Alg. 3): one whose update or report did not arrive before the barrier closed is
    // neither flagged nor cleared by it. At the end of pre-train such an agent leaves base_comm
    // for low_comm, ComA's interval for an agent it has no evidence against (not flagged), and is
    // decided at its next evaluation.
    std::vector<bool> decide(rewards.size());
    for (std::size_t j = 0; j < rewards.size(); ++j) {
      decide[j] = evaluated[j];
      if (last_pretrain && !evaluated[j]) intervals[j] = cfg_.coma.low_comm;
      if (decide[j]) decided.push_back(static_cast<int>(j));
    }
    update_comm_intervals(rewards, cfg_.coma, intervals, &decide);
    return decided;
  }
  bool flags(int interval) const override { return interval != cfg_.coma.low_comm; }
  bool flags_agents() const override { return true; }
  bool sets_intervals() const override { return true; }
  int pretrain_rounds() const override { return cfg_.coma.wait_train; }
  long pretrain_evaluations() const override { return cfg_.coma.wait_train / cfg_.coma.base_comm; }

 private:
  bool pretrain(long k) const { return k <= cfg_.coma.wait_train; }
  long last_pretrain_eval_;  // the last pre-train cross-evaluation round
};
}  // namespace

std::unique_ptr<Strategy> make_coma_strategy(const StrategyConfig& cfg) {
  return std::make_unique<ComaStrategy>(cfg);
}

}  // namespace fedrl
