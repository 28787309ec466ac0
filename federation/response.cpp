#include "federation/response.hpp"

#include "engine/trace.hpp"
#include "federation/detectors/detector.hpp"
#include "federation/strategies/strategy.hpp"

namespace fedrl {

Response::Response(ResponseKind kind, const Detector* detector, const Strategy* strategy,
                   ComaConfig coma, int n, TraceSink* trace, std::uint32_t flag_kind)
    : detector_(detector),
      strategy_(strategy),
      coma_(coma),
      excludes_(detector != nullptr && kind == ResponseKind::kExclude),
      intervals_(detector != nullptr && kind == ResponseKind::kInterval),
      trace_(trace),
      flag_kind_(flag_kind),
      state_(static_cast<std::size_t>(n), 0) {}

void Response::record(Time t, long k, int j, bool f) {
  decisions_.push_back(DetectionDecision{t, k, j, f});
  char& state = state_[static_cast<std::size_t>(j)];
  if (f != (state != 0)) trace_->record(t, flag_kind_, j, k, f ? 1 : 0);
  state = f ? 1 : 0;
}

bool Response::decide(Time t, long k, const std::vector<int>& agents, std::vector<int>& comm) {
  bool changed = false;
  for (int j : agents) {
    int& c = comm[static_cast<std::size_t>(j)];
    const bool f = detector_ != nullptr ? detector_->flagged(j) : strategy_->flags(c);
    decisions_.push_back(DetectionDecision{t, k, j, f});
    char& state = state_[static_cast<std::size_t>(j)];
    if (detector_ != nullptr && f != (state != 0)) trace_->record(t, flag_kind_, j, k, f ? 1 : 0);
    state = f ? 1 : 0;
    if (intervals_) {
      c = !f ? coma_.low_comm : c == coma_.low_comm ? coma_.high_comm : 2 * c;
      changed = true;
    }
  }
  return changed;
}

}  // namespace fedrl
