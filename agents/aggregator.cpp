#include "agents/aggregator.hpp"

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

const std::vector<AggregatorEntry>& aggregator_registry() {
  static const std::vector<AggregatorEntry> table = {
      {"mean", make_mean_aggregator, "the paper's smoothing average: R = the mean"},
      {"median", make_median_aggregator,
       "coordinate-wise median (even c: mean of the two middle values); needs c > 2f"},
      {"trimmed_mean", make_trimmed_mean_aggregator,
       "per coordinate, the mean without the f largest and f smallest values; needs c > 2f"},
      {"krum", make_krum_aggregator,
       "the input with the least sum of squared distances to its c - f - 2 nearest others; "
       "needs c > 2f + 2"},
      {"multi_krum", make_multi_krum_aggregator,
       "the mean of the defense.q inputs of least Krum score (0: c - f); needs c > 2f + 2"},
      {"geometric_median", make_geometric_median_aggregator,
       "Weiszfeld iterations from the coordinate-wise median; needs c > 2f"},
      {"centered_clipping", make_centered_clipping_aggregator,
       "from the coordinate-wise median, L steps of the mean of the differences clipped to tau; "
       "needs c > 2f"},
      {"norm_clipping", make_norm_clipping_aggregator,
       "the mean of the inputs scaled to at most the median input norm; needs c > 2f"},
  };
  return table;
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

bool value_less(double a, double b) {
  if (std::isnan(b)) return !std::isnan(a);
  if (std::isnan(a)) return false;
  return a < b;
}

double median_in_place(std::vector<double>& v) {
  FEDRL_CHECK(!v.empty());
  std::sort(v.begin(), v.end(), value_less);
  const std::size_t c = v.size();
  return c % 2 == 1 ? v[c / 2] : (v[c / 2 - 1] + v[c / 2]) / 2;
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
  AggInputs rest;
  rest.reserve(xs.size());
  for (std::size_t t : leave_out) {
    rest.clear();
    for (std::size_t u = 0; u < xs.size(); ++u)
      if (u != t) rest.push_back(xs[u]);
    out.push_back(aggregate(rest));
  }
  return out;
}

std::vector<Reply> Aggregator::replies(AggInputs inputs, const SmoothingWeights& w,
                                       const std::vector<int>& targets) const {
  inputs = sorted_by_agent(std::move(inputs));
  const int m = static_cast<int>(inputs.size());
  FEDRL_CHECK_EQ(w.m, m);
  std::vector<std::size_t> at;  // the targets' indices in inputs
  for (int id : targets) {
    const auto it = std::find_if(inputs.begin(), inputs.end(),
                                 [id](const AggInput& x) { return x.agent == id; });
    FEDRL_CHECK(it != inputs.end());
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
  std::vector<Params> r;
  if (scope_all())
    r.assign(at.size(), aggregate(inputs));
  else
    r = aggregate_without(inputs, at);
  for (std::size_t k = 0; k < at.size(); ++k) {
    const AggInput& x = inputs[at[k]];
    out.push_back(Reply{x.agent, w.alpha * *x.theta + (1.0 - w.alpha) * r[k], w, false});
  }
  return out;
}

Reply Aggregator::reply(AggInputs inputs, const SmoothingWeights& w, int target) const {
  return replies(std::move(inputs), w, {target}).front();
}

}  // namespace fedrl
