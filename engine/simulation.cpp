#include "engine/simulation.hpp"

#include "engine/check.hpp"

namespace fedrl {

EventId Simulation::schedule_at(Time at, Handler h) {
  FEDRL_CHECK_GE(at, now_);
  std::uint32_t slot;
  if (!free_slots_.empty()) {
    slot = free_slots_.back();
    free_slots_.pop_back();
  } else {
    slot = static_cast<std::uint32_t>(slots_.size());
    slots_.emplace_back();
  }
  const std::uint64_t seq = queue_.push(at, slot);
  slots_[slot].seq = seq;
  slots_[slot].handler = std::move(h);
  ++live_;
  return EventId{slot, seq};
}

bool Simulation::cancel(EventId id) {
  if (id.slot >= slots_.size()) return false;
  Slot& s = slots_[id.slot];
  if (s.seq != id.seq || !s.handler) return false;
  s.handler = nullptr;  // the heap entry stays and is skipped when popped
  s.seq = ~std::uint64_t{0};
  --live_;
  return true;
}

// Pops the next live event with time <= limit into `out`; false if there is none.
bool Simulation::pop_next(Time limit, Handler& out) {
  for (;;) {
    if (cosim_ != nullptr && cosim_->busy()) {
      Time horizon = queue_.empty() ? kTimeNever : queue_.top().time;
      if (horizon > limit) horizon = limit;
      cosim_->advance_until(*this, horizon);
    }
    if (queue_.empty()) {
      if (cosim_ != nullptr && cosim_->busy() && limit == kTimeNever) continue;
      return false;
    }
    const auto& top = queue_.top();
    if (top.time > limit) return false;
    auto e = queue_.pop();
    Slot& s = slots_[e.payload];
    if (s.seq != e.seq) {  // cancelled; its slot was already counted out of live_
      free_slots_.push_back(e.payload);
      continue;
    }
    now_ = e.time;
    out = std::move(s.handler);
    s.handler = nullptr;
    s.seq = ~std::uint64_t{0};
    free_slots_.push_back(e.payload);
    --live_;
    return true;
  }
}

void Simulation::run_until(Time limit) {
  stopped_ = false;
  Handler h;
  while (!stopped_ && pop_next(limit, h)) {
    ++executed_;
    last_event_ = now_;
    h();
    h = nullptr;
  }
  if (!stopped_ && limit != kTimeNever && limit > now_) now_ = limit;
}

}  // namespace fedrl
