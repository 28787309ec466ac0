#include "federation/aggregators/aggregator.hpp"

#include <algorithm>
#include <cmath>

#include "engine/check.hpp"

namespace fedrl {

std::unique_ptr<Aggregator> make_mean_aggregator(const AggregatorConfig& cfg);
std::unique_ptr<Aggregator> make_median_aggregator(const AggregatorConfig& cfg);
std::unique_ptr<Aggregator> make_trimmed_mean_aggregator(const AggregatorConfig& cfg);
std::unique_ptr<Aggregator> make_krum_aggregator(const AggregatorConfig& cfg);
std::unique_ptr<Aggregator> make_multi_krum_aggregator(const AggregatorConfig& cfg);
std::unique_ptr<Aggregator> make_geometric_median_aggregator(const AggregatorConfig& cfg);
std::unique_ptr<Aggregator> make_centered_clipping_aggregator(const AggregatorConfig& cfg);
std::unique_ptr<Aggregator> make_norm_clipping_aggregator(const AggregatorConfig& cfg);
ParamSpecs multi_krum_params();
ParamSpecs geometric_median_params();
ParamSpecs centered_clipping_params();

namespace {
// The compiled-in components, then those added at run time (add_aggregator).
Registry<Aggregator, AggregatorConfig>& aggregator_table() {
  static Registry<Aggregator, AggregatorConfig> table = {
      {"mean", make_mean_aggregator, "the paper's smoothing average: R = the mean"},
      {"median", make_median_aggregator,
       "coordinate-wise median (even c: mean of the two middle values); needs c > 2f"},
      {"trimmed_mean", make_trimmed_mean_aggregator,
       "per coordinate, the mean without the f largest and f smallest values; needs c > 2f"},
      {"krum", make_krum_aggregator,
       "the input with the least sum of squared distances to its c - f - 2 nearest others; "
       "needs c > 2f + 2"},
      {"multi_krum", make_multi_krum_aggregator,
       "the mean of the defense.q inputs of least Krum score (0: c - f); needs c > 2f + 2",
       multi_krum_params},
      {"geometric_median", make_geometric_median_aggregator,
       "Weiszfeld iterations from the coordinate-wise median; needs c > 2f",
       geometric_median_params},
      {"centered_clipping", make_centered_clipping_aggregator,
       "from the coordinate-wise median, L steps of the mean of the differences clipped to tau; "
       "needs c > 2f",
       centered_clipping_params},
      {"norm_clipping", make_norm_clipping_aggregator,
       "the mean of the inputs scaled to at most the median input norm; needs c > 2f"},
  };
  return table;
}
}  // namespace

const std::vector<AggregatorEntry>& aggregator_registry() { return aggregator_table().entries(); }

void add_aggregator(AggregatorEntry e) { aggregator_table().add(std::move(e)); }

const ParamSet& aggregator_defaults() {
  static const ParamSet defaults = defaults_of(registered_params(aggregator_registry()));
  return defaults;
}

std::unique_ptr<Aggregator> make_aggregator(const AggregatorConfig& cfg) {
  return make_registered(aggregator_registry(), cfg.name, cfg);
}

std::vector<std::string> aggregator_names() { return registered_names(aggregator_registry()); }

AggInputs sorted_by_agent(AggInputs xs) {
  std::sort(xs.begin(), xs.end(),
            [](const AggInput& a, const AggInput& b) { return a.agent < b.agent; });
  return xs;
}

double median_in_place(std::vector<double>& v) {
  FEDRL_CHECK(!v.empty());
  const auto less = [](double a, double b) { return value_less(a, b); };
  const std::size_t c = v.size();
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(c / 2);
  std::nth_element(v.begin(), mid, v.end(), less);
  if (c % 2 == 1) return *mid;
  return (*std::max_element(v.begin(), mid, less) + *mid) / 2;
}

AggInputs without(const AggInputs& xs, std::size_t t) {
  AggInputs rest;
  rest.reserve(xs.size());
  for (std::size_t u = 0; u < xs.size(); ++u)
    if (u != t) rest.push_back(xs[u]);
  return rest;
}

Params mean_of(const AggInputs& xs) {
  FEDRL_CHECK(!xs.empty());
  Params sum = *xs.front().theta;
  for (std::size_t j = 1; j < xs.size(); ++j) sum += *xs[j].theta;
  return sum / static_cast<double>(xs.size());
}

std::vector<Params> Aggregator::aggregate_without(const AggInputs& xs,
                                                  const std::vector<std::size_t>& leave_out) const {
  std::vector<Params> out;
  out.reserve(leave_out.size());
  for (std::size_t t : leave_out) out.push_back(aggregate(without(xs, t)));
  return out;
}

std::vector<Reply> Aggregator::replies(AggInputs inputs, const SmoothingWeights& w,
                                       const std::vector<int>& targets) const {
  inputs = sorted_by_agent(std::move(inputs));
  const int m = static_cast<int>(inputs.size());
  FEDRL_CHECK_EQ(w.m, m);
  std::vector<std::size_t> at;  // the targets' indices in inputs (in agent order)
  for (int id : targets) {
    const auto it = std::lower_bound(inputs.begin(), inputs.end(), id,
                                     [](const AggInput& x, int v) { return x.agent < v; });
    FEDRL_CHECK(it != inputs.end() && it->agent == id);
    at.push_back(static_cast<std::size_t>(it - inputs.begin()));
  }
  std::vector<Reply> out;
  out.reserve(at.size());
  const int c = scope_all() ? m : m - 1;
  if (m == 1 || c < min_inputs()) {
    for (std::size_t t : at)
      out.push_back(Reply{inputs[t].agent, *inputs[t].theta,
                          m == 1 ? w : SmoothingWeights{1.0, 0.0, 1}, m > 1});
    return out;
  }
  const std::vector<Params> r =
      scope_all() ? std::vector<Params>{aggregate(inputs)} : aggregate_without(inputs, at);
  for (std::size_t k = 0; k < at.size(); ++k) {
    const AggInput& x = inputs[at[k]];
    out.push_back(
        Reply{x.agent, w.alpha * *x.theta + (1.0 - w.alpha) * r[scope_all() ? 0 : k], w, false});
  }
  return out;
}

namespace {
constexpr std::size_t kNone = static_cast<std::size_t>(-1);

// The inputs on the coordinates `live`, one column per input.
Eigen::MatrixXd gather(const AggInputs& xs, const std::vector<Eigen::Index>& live) {
  Eigen::MatrixXd x(static_cast<Eigen::Index>(live.size()), static_cast<Eigen::Index>(xs.size()));
  for (std::size_t k = 0; k < live.size(); ++k)
    for (std::size_t j = 0; j < xs.size(); ++j)
      x(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(j)) = (*xs[j].theta)[live[k]];
  return x;
}

// Per coordinate, which inputs disagree there: kNone if none (all agree), u if all but input u
// agree, kNone - 1 if more (or if m = 2 and they differ: then either is the odd one).
std::vector<std::size_t> odd_one_out(const AggInputs& xs) {
  const Eigen::Index d = xs.front().theta->size();
  const std::size_t m = xs.size();
  std::vector<std::size_t> out(static_cast<std::size_t>(d), kNone - 1);
  for (Eigen::Index i = 0; i < d; ++i) {
    const double a = (*xs[0].theta)[i];
    std::size_t differ = 0, first = kNone;
    for (std::size_t j = 1; j < m && differ < 2; ++j)
      if (!((*xs[j].theta)[i] == a) && differ++ == 0) first = j;
    if (differ == 0) {
      out[static_cast<std::size_t>(i)] = kNone;
    } else if (differ == 1 && m > 2) {
      out[static_cast<std::size_t>(i)] = first;  // only input `first` differs from the others
    } else if (m > 2) {
      // Input 0 is the odd one if all the others agree (with input 1, which differs from it).
      const double b = (*xs[1].theta)[i];
      bool rest_agree = true;
      for (std::size_t j = 2; j < m && rest_agree; ++j) rest_agree = (*xs[j].theta)[i] == b;
      if (rest_agree) out[static_cast<std::size_t>(i)] = 0;
    }
  }
  return out;
}
}  // namespace

Params FromMedian::run(const Eigen::MatrixXd& x, const std::vector<Eigen::Index>& live,
                       Eigen::Index skip, Params v) const {
  double fixed_sq = 0.0;  // v's squared norm off `live`, summed in coordinate order
  for (Eigen::Index i = 0, k = 0; i < v.size(); ++i) {
    if (k < static_cast<Eigen::Index>(live.size()) && live[static_cast<std::size_t>(k)] == i)
      ++k;
    else
      fixed_sq += v[i] * v[i];
  }
  Eigen::VectorXd u(static_cast<Eigen::Index>(live.size()));
  for (std::size_t k = 0; k < live.size(); ++k) u[static_cast<Eigen::Index>(k)] = v[live[k]];
  refine(x, skip, u, fixed_sq);
  for (std::size_t k = 0; k < live.size(); ++k) v[live[k]] = u[static_cast<Eigen::Index>(k)];
  return v;
}

Params FromMedian::from(const AggInputs& xs, Params v) const {
  std::vector<Eigen::Index> live;  // the coordinates on which the inputs differ
  const std::vector<std::size_t> odd = odd_one_out(xs);
  for (std::size_t i = 0; i < odd.size(); ++i)
    if (odd[i] != kNone) live.push_back(static_cast<Eigen::Index>(i));
  return run(gather(xs, live), live, -1, std::move(v));
}

Params FromMedian::aggregate(const AggInputs& xs) const { return from(xs, coordinate_median(xs)); }

std::vector<Params> FromMedian::aggregate_without(const AggInputs& xs,
                                                  const std::vector<std::size_t>& leave_out) const {
  // One gathered matrix serves every reduced set whose differing coordinates are those of all the
  // inputs, i.e. unless t is the one input that differs on some coordinate.
  const std::vector<std::size_t> odd = odd_one_out(xs);
  std::vector<Eigen::Index> live;
  for (std::size_t i = 0; i < odd.size(); ++i)
    if (odd[i] != kNone) live.push_back(static_cast<Eigen::Index>(i));
  const Eigen::MatrixXd x = gather(xs, live);
  std::vector<Params> out = coordinate_median_without(xs, leave_out);
  for (std::size_t k = 0; k < leave_out.size(); ++k) {
    const std::size_t t = leave_out[k];
    if (xs.size() <= 2 || std::find(odd.begin(), odd.end(), t) != odd.end())
      out[k] = from(without(xs, t), std::move(out[k]));
    else
      out[k] = run(x, live, static_cast<Eigen::Index>(t), std::move(out[k]));
  }
  return out;
}

Reply Aggregator::reply(AggInputs inputs, const SmoothingWeights& w, int target) const {
  return replies(std::move(inputs), w, {target}).front();
}

}  // namespace fedrl
