// The server's aggregation rule (SPEC section 9), a component registered by the name a scenario
// uses (`defense.aggregator`; one file each, aggregator_<name>.cpp). From the inputs of a closed
// round (agent ids and their theta^-), the server replies to each participant i
//   theta_i^+ = alpha theta_i^- + (1 - alpha) R_i,
//   scope "others" (default): R_i = Agg({theta_j^- : j in the round, j != i}), c = m - 1 inputs;
//   scope "all":              R   = Agg(all m inputs), one R for every participant, c = m;
// alpha from the schedule (SmoothingWeights, over the m inputs). With Agg = mean and scope
// "others" this is the paper's smoothing average: (1 - alpha) mean_{j != i} = beta sum_{j != i}.
// Worked example (scope others, Agg = mean, alpha = 0.5): inputs x0 = (0, 0), x1 = (3, 6),
// x2 = (6, 0); R_0 = (4.5, 3), theta_0^+ = 0.5 (0, 0) + 0.5 (4.5, 3) = (2.25, 1.5).
//
// Every rule is deterministic (fixed iteration counts, ties broken by the lowest agent id) and
// invariant to the order in which inputs are given (they are sorted by agent id first). A rule
// sees only the updates that arrived: a missing update is never filled in (not with zeros).
//
// Too few inputs: a rule needs c >= min_inputs() (most robust rules c > 2f). A reply whose c is
// below that (ComA rounds, deadline and async rounds can be small) is the agent's own parameters,
// theta_i^+ = theta_i^-, with weights alpha = 1, beta = 0 (nothing to learn from it), and is
// counted as a fallback. A reply with m = 1 (no other input) is the agent's own parameters for
// every rule and is not a fallback. Scenarios whose full rounds cannot satisfy the rule are
// refused before they run (scenarios/scenario.cpp).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "agents/policy.hpp"
#include "engine/registry.hpp"
#include "federation/aggregation.hpp"

namespace fedrl {

class WorkerPool;

// Every rule's own keys at their defaults (a rule reads its keys from AggregatorConfig::params).
const ParamSet& aggregator_defaults();

struct AggregatorConfig {
  std::string name = "mean";
  std::string scope = "others";  // "others" | "all"
  int f = 1;                     // the number of adversaries the rule assumes
  // The scenario's values, where a rule reads the keys it declares (its registry entry's
  // `params`: e.g. multi_krum's defense.q), and names them in messages.
  ParamSet params = aggregator_defaults();
};

// One input of a round: an agent and its theta^- (not owned).
struct AggInput {
  int agent;
  const Params* theta;
};
using AggInputs = std::vector<AggInput>;

struct Reply {
  int agent = 0;
  Params theta;              // theta_i^+
  SmoothingWeights weights;  // what produced it ({1, 0, 1} for a fallback)
  bool fallback = false;     // too few inputs for the rule: the agent's own parameters
};

class Aggregator {
 public:
  explicit Aggregator(AggregatorConfig cfg) : cfg_(std::move(cfg)) {}
  virtual ~Aggregator() = default;
  const AggregatorConfig& config() const { return cfg_; }
  bool scope_all() const { return cfg_.scope == "all"; }
  // Threads a rule may split its loops over (results identical to one thread's); null: none.
  void set_pool(WorkerPool* pool) { pool_ = pool; }

  // The fewest inputs the rule works with.
  virtual int min_inputs() const { return 1; }
  // Refuses (ParamSet::fail on config().params) what the rule's own keys cannot do with c inputs
  // per reply; `where` describes the configuration for the message.
  virtual void check_inputs(int /*c*/, const std::string& /*where*/) const {}
  // R = Agg(xs): xs sorted by agent id, xs.size() >= min_inputs(), all of one size.
  virtual Params aggregate(const AggInputs& xs) const = 0;
  // R_i = Agg(xs without xs[t]) for each index t in `leave_out`; the default calls aggregate()
  // on each reduced set (a rule overrides it where it can share work between the replies).
  virtual std::vector<Params> aggregate_without(const AggInputs& xs,
                                                const std::vector<std::size_t>& leave_out) const;

  // The replies of a round (or a late answer that joins it) to `targets`, agent ids among the
  // inputs, from the round's inputs in any order; w from the schedule with w.m = inputs.size().
  virtual std::vector<Reply> replies(AggInputs inputs, const SmoothingWeights& w,
                                     const std::vector<int>& targets) const;
  // The one reply to agent `target` against the inputs the server holds (async rounds); the
  // default is replies(inputs, w, {target}).
  virtual Reply reply(AggInputs inputs, const SmoothingWeights& w, int target) const;

 protected:
  AggregatorConfig cfg_;
  WorkerPool* pool_ = nullptr;
};

// A rule that iterates from the coordinate-wise median v (geometric_median, centered_clipping).
// On a coordinate where every input agrees, v and every iterate keep that value (each step moves v
// along the x_j - v, zero there), so the iterations run on the other coordinates only: `x` holds
// the inputs restricted to them (one column per input, agent order; column `skip` is not an
// input, -1: none), `v` the start there, and `fixed_sq_norm` the squared norm of v on the agreeing
// coordinates (||v||^2 = it + ||v_x||^2).
class FromMedian : public Aggregator {
 public:
  using Aggregator::Aggregator;
  Params aggregate(const AggInputs& xs) const override;
  std::vector<Params> aggregate_without(const AggInputs& xs,
                                        const std::vector<std::size_t>& leave_out) const override;

 protected:
  virtual void refine(const Eigen::MatrixXd& x, Eigen::Index skip, Eigen::VectorXd& v,
                      double fixed_sq_norm) const = 0;

 private:
  Params from(const AggInputs& xs, Params v) const;
  Params run(const Eigen::MatrixXd& x, const std::vector<Eigen::Index>& live, Eigen::Index skip,
             Params v) const;
};

// The registry (the table is in aggregator.cpp; each aggregator_<name>.cpp defines its factory).
using AggregatorEntry = RegistryEntry<Aggregator, AggregatorConfig>;
const std::vector<AggregatorEntry>& aggregator_registry();
// Adds a component defined at run time (a built-in name is refused: engine/registry.hpp).
void add_aggregator(AggregatorEntry e);
std::unique_ptr<Aggregator> make_aggregator(const AggregatorConfig& cfg);  // null if unknown
std::vector<std::string> aggregator_names();

// Inputs sorted by agent id (the order every rule computes in).
AggInputs sorted_by_agent(AggInputs xs);

// Pieces several rules share.
// A strict weak order on doubles with NaN above every number (so a poisoned input cannot break a
// sort).
inline bool value_less(double a, double b) {
  if (std::isnan(b)) return !std::isnan(a);
  if (std::isnan(a)) return false;
  return a < b;
}
// The median of values (reordered in place; even count: the mean of the two middle values).
double median_in_place(std::vector<double>& v);
// xs without its entry t.
AggInputs without(const AggInputs& xs, std::size_t t);
// The coordinate-wise median (even c: the mean of the two middle values).
Params coordinate_median(const AggInputs& xs);
// coordinate_median(without(xs, t)) for each t in leave_out, the same values, from one sort of
// each coordinate.
std::vector<Params> coordinate_median_without(const AggInputs& xs,
                                              const std::vector<std::size_t>& leave_out);
// The mean of the inputs, summed in their order.
Params mean_of(const AggInputs& xs);
// Krum scores: score(j) = the sum of the squared distances from x_j to its `neighbours` nearest
// other inputs (in the order of xs).
std::vector<double> krum_scores(const AggInputs& xs, int neighbours);
// krum_scores(without(xs, t), neighbours) for each t in leave_out, indexed like xs (entry t
// unused), from one distance matrix and one sorted row per input.
std::vector<std::vector<double>> krum_scores_without(const AggInputs& xs, int neighbours,
                                                     const std::vector<std::size_t>& leave_out);
// Indices of xs (but `skip`) ordered by increasing score, ties by the lower agent id.
std::vector<std::size_t> by_score(const AggInputs& xs, const std::vector<double>& score,
                                  std::size_t skip = static_cast<std::size_t>(-1));

}  // namespace fedrl
