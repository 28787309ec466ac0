// `range_noise` (FedPG-BR's "random noise" attacker, SPEC 12): trains honestly and sends its own
// update with, on each parameter tensor (a layer's weights, its biases, ...; a tabular policy is
// one tensor), every coordinate plus U(-1, 1) * 3 * (max - min of that tensor), drawn from the
// adversary's own stream in coordinate order. Under a gradient strategy: g + noise of 3 times each
// tensor's range.
// Example: one tensor (1, 3), range 2: each coordinate + u * 6, u uniform in [-1, 1): (1 + 6 u_0,
// 3 + 6 u_1).
#include <algorithm>

#include "engine/rng.hpp"
#include "federation/attacks/attack.hpp"

namespace fedrl {
namespace {
class RangeNoiseAttack final : public Attack {
 public:
  using Attack::Attack;
  bool trains() const override { return true; }
  Params share(const AttackInput& in) override {
    Params out = in.own;
    const Eigen::Index n = out.size();
    std::vector<Eigen::Index> starts =
        in.tensors != nullptr ? *in.tensors : std::vector<Eigen::Index>{0};
    starts.push_back(n);
    for (std::size_t t = 0; t + 1 < starts.size(); ++t) {
      const Eigen::Index a = starts[t], len = starts[t + 1] - starts[t];
      if (len <= 0) continue;
      const auto seg = in.own.segment(a, len);
      const double range = seg.maxCoeff() - seg.minCoeff();
      for (Eigen::Index i = a; i < a + len; ++i) out[i] += in.rng.uniform(-1.0, 1.0) * 3.0 * range;
    }
    return out;
  }
};
}  // namespace

std::unique_ptr<Attack> make_range_noise_attack(const AttackConfig& cfg) {
  return std::make_unique<RangeNoiseAttack>(cfg);
}

}  // namespace fedrl
