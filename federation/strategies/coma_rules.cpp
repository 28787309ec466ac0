#include "federation/strategies/coma_rules.hpp"

#include <limits>
#include <numeric>

#include "engine/check.hpp"
#include "engine/rng.hpp"

namespace fedrl {

void update_comm_intervals(const std::vector<std::vector<double>>& rewards, const ComaConfig& cfg,
                           std::vector<int>& comm, const std::vector<bool>* only) {
  FEDRL_CHECK_EQ(rewards.size(), comm.size());
  if (only != nullptr) FEDRL_CHECK_EQ(only->size(), comm.size());
  for (std::size_t j = 0; j < comm.size(); ++j) {
    if (rewards[j].empty() || (only != nullptr && !(*only)[j])) continue;
    const std::size_t n = rewards[j].size();
    const std::size_t from =
        cfg.window > 0 && n > static_cast<std::size_t>(cfg.window) ? n - cfg.window : 0;
    const double avg = std::accumulate(rewards[j].begin() + static_cast<std::ptrdiff_t>(from),
                                       rewards[j].end(), 0.0) /
                       static_cast<double>(n - from);
    if (avg >= cfg.r_th)
      comm[j] = cfg.low_comm;
    else if (comm[j] != cfg.low_comm)  // doubled, up to the largest int (then: never again)
      comm[j] = comm[j] > std::numeric_limits<int>::max() / 2 ? std::numeric_limits<int>::max()
                                                              : 2 * comm[j];
    else
      comm[j] = cfg.high_comm;
  }
}

std::vector<int> random_derangement(int n, Rng& rng) {
  FEDRL_CHECK(n >= 2);
  std::vector<int> p(n);
  for (;;) {  // rejection: a uniform permutation is a derangement with probability ~1/e
    std::iota(p.begin(), p.end(), 0);
    for (int i = n - 1; i > 0; --i) std::swap(p[i], p[rng.uniform_int(i + 1)]);
    bool ok = true;
    for (int i = 0; i < n && ok; ++i) ok = p[i] != i;
    if (ok) return p;
  }
}

}  // namespace fedrl
