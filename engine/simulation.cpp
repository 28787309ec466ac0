#include "engine/simulation.hpp"

#include "engine/check.hpp"
#include "engine/workers.hpp"

namespace fedrl {

Simulation::Simulation() = default;
Simulation::~Simulation() = default;

std::uint32_t Simulation::take_slot() {
  if (!free_slots_.empty()) {
    const std::uint32_t slot = free_slots_.back();
    free_slots_.pop_back();
    return slot;
  }
  slots_.emplace_back();
  return static_cast<std::uint32_t>(slots_.size() - 1);
}

EventId Simulation::place(std::uint32_t slot, std::uint64_t seq, Handler h, Sync sync) {
  slots_[slot].seq = seq;
  slots_[slot].handler = std::move(h);
  slots_[slot].sync = sync;
  ++live_;
  return EventId{slot, seq};
}

EventId Simulation::schedule_at(Time at, Handler h, Sync sync) {
  FEDRL_CHECK_GE(at, now_);
  const std::uint32_t slot = take_slot();
  return place(slot, queue_.push(at, slot), std::move(h), sync);
}

Ticket Simulation::reserve() { return Ticket{queue_.reserve_seq()}; }

EventId Simulation::schedule_reserved(Ticket t, Time at, Handler h, Sync sync) {
  FEDRL_CHECK_GE(at, now_);
  FEDRL_CHECK(t.seq != ~std::uint64_t{0});
  const std::uint32_t slot = take_slot();
  queue_.push_reserved(at, t.seq, slot);
  return place(slot, t.seq, std::move(h), sync);
}

void Simulation::set_workers(int n) {
  FEDRL_CHECK_GE(n, 1);
  FEDRL_CHECK(deferred_.empty());
  pool_ = n > 1 ? std::make_unique<WorkerPool>(n) : nullptr;
}

int Simulation::workers() const { return pool_ ? pool_->threads() : 1; }

void Simulation::defer(Handler work, Handler then) {
  if (deferred_.empty()) {
    deferred_at_ = now_;
    deferred_seq_ = queue_.next_seq();
  }
  deferred_.push_back(Deferred{std::move(work), std::move(then)});
}

void Simulation::complete_deferred() {
  if (deferred_.empty()) return;
  FEDRL_CHECK_EQ(now_, deferred_at_);
  std::vector<Deferred> jobs;
  jobs.swap(deferred_);  // a `then` may defer new work: it completes in a later batch
  std::vector<std::exception_ptr> failed(jobs.size());  // what each job's work threw
  for_each(pool_.get(), jobs.size(), [&](std::size_t i) {
    if (!jobs[i].work) return;
    try {
      jobs[i].work();
    } catch (...) {
      failed[i] = std::current_exception();
    }
  });
  // In order, as if each job had run in place: the first failure surfaces after the jobs
  // deferred before it have carried their results in.
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (failed[i]) std::rethrow_exception(failed[i]);
    jobs[i].then();
  }
  jobs.clear();
  if (deferred_.empty()) deferred_.swap(jobs);  // its capacity serves the next batch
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
    if (!deferred_.empty() &&
        (queue_.empty() || queue_.top().time > deferred_at_ || queue_.top().seq >= deferred_seq_)) {
      complete_deferred();  // before anything that may read what the work changes
      continue;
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
    const bool sync = s.sync == Sync::kCompleteDeferred;
    free_slots_.push_back(e.payload);
    --live_;
    if (sync) complete_deferred();  // its `then`s may schedule: the slot is free already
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
  complete_deferred();  // after stop(): the jobs its handler deferred
  if (!stopped_ && limit != kTimeNever && limit > now_) now_ = limit;
}

}  // namespace fedrl
