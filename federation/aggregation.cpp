#include "federation/aggregation.hpp"

#include <algorithm>

#include "engine/check.hpp"
#include "engine/workers.hpp"

namespace fedrl {

SmoothingWeights smoothing_weights(const std::string& schedule, long k, double t, int m,
                                   double alpha_min) {
  FEDRL_CHECK(m >= 1);
  SmoothingWeights w;
  w.m = m;
  if (m == 1) return w;
  FEDRL_CHECK(alpha_min >= 0.0 && alpha_min <= 1.0);
  const double floor = std::max(1.0 / m, alpha_min);
  if (schedule == "constant") {
    w.alpha = floor;
  } else {
    FEDRL_CHECK(schedule == "linear");
    // Past 2 t alpha is at its floor (1 - 2 (1 - floor) <= floor): capping k / t there keeps it
    // finite for a tiny t (k / 1e-310 is inf, and (1 - floor) * inf is NaN when floor = 1).
    const double frac = t > 0 ? std::min(static_cast<double>(k) / t, 2.0) : 1.0;
    w.alpha = std::clamp(1.0 - (1.0 - floor) * frac, floor, 1.0);
  }
  w.beta = (1.0 - w.alpha) / (m - 1);
  return w;
}

namespace {
// Vectors read one after the other are separate blocks of memory: the hardware prefetcher starts
// over at each, so loops over many of them (bound by memory) request the next ones ahead.
constexpr std::size_t kAhead = 4;
// The pool for a loop over `count` vectors of `size` elements: none under 2^18 elements, where
// waking the other threads costs more than they save.
WorkerPool* pool_for(WorkerPool* pool, std::size_t count, Eigen::Index size) {
  return static_cast<double>(count) * static_cast<double>(size) < (1 << 18) ? nullptr : pool;
}
void prefetch(const double* p, Eigen::Index n) {
  const char* c = reinterpret_cast<const char*>(p);
  const Eigen::Index bytes = n * static_cast<Eigen::Index>(sizeof(double));
  for (Eigen::Index byte = 0; byte < bytes; byte += 64) __builtin_prefetch(c + byte);
}
}  // namespace

Params ordered_sum(const std::vector<const Params*>& xs, Eigen::Index size, WorkerPool* pool) {
  Params sum = Params::Zero(size);
  // One contiguous range of coordinates per thread (whole cache lines of 8 doubles): each
  // thread streams its part of every x, in order. Many small ranges would be slower: the
  // hardware prefetcher needs long runs.
  pool = pool_for(pool, xs.size(), size);
  const Eigen::Index parts = pool != nullptr ? pool->threads() : 1;
  const Eigen::Index step = ((size + parts - 1) / parts + 7) / 8 * 8;
  for_each(
      pool, static_cast<std::size_t>(parts),
      [&](std::size_t b) {
        const Eigen::Index lo = std::min(size, static_cast<Eigen::Index>(b) * step);
        const Eigen::Index len = std::min(step, size - lo);
        if (len == 0) return;
        auto part = sum.segment(lo, len);
        for (std::size_t j = 0; j < std::min(kAhead, xs.size()); ++j)
          prefetch(xs[j]->data() + lo, len);
        for (std::size_t j = 0; j < xs.size(); ++j) {
          if (j + kAhead < xs.size()) prefetch(xs[j + kAhead]->data() + lo, len);
          part += xs[j]->segment(lo, len);
        }
      },
      1);
  return sum;
}

std::vector<std::pair<int, Params>> smoothing_average(
    std::vector<std::pair<int, const Params*>> inputs, const SmoothingWeights& w,
    WorkerPool* pool) {
  std::sort(inputs.begin(), inputs.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<int, Params>> out;
  if (inputs.empty()) return out;
  FEDRL_CHECK_EQ(static_cast<int>(inputs.size()), w.m);
  const Eigen::Index d = inputs.front().second->size();
  std::vector<const Params*> xs;
  xs.reserve(inputs.size());
  for (const auto& [id, x] : inputs) {
    FEDRL_CHECK_EQ(x->size(), d);
    xs.push_back(x);
  }
  const Params sum = ordered_sum(xs, d, pool);
  out.resize(inputs.size());
  for_each(pool_for(pool, inputs.size(), d), inputs.size(), [&](std::size_t t) {
    if (t + kAhead < inputs.size()) prefetch(inputs[t + kAhead].second->data(), d);
    const Params& x = *inputs[t].second;
    out[t] = {inputs[t].first, w.alpha * x + w.beta * (sum - x)};
  });
  return out;
}

}  // namespace fedrl
