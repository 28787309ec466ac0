// A min-priority queue of plain-data events ordered by (time, sequence number). The sequence
// number is assigned at push time, so events at equal times pop in the order they were pushed.
// A 4-ary implicit heap: shallower than a binary heap, and its children share a cache line.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "engine/check.hpp"
#include "engine/time.hpp"

namespace fedrl {

template <class Payload>
class EventQueue {
 public:
  struct Entry {
    Time time;
    std::uint64_t seq;
    Payload payload;
  };

  // Returns the sequence number given to the event.
  std::uint64_t push(Time time, Payload payload) {
    const std::uint64_t seq = next_seq_++;
    heap_.push_back(Entry{time, seq, std::move(payload)});
    sift_up(heap_.size() - 1);
    return seq;
  }

  bool empty() const { return heap_.empty(); }
  std::size_t size() const { return heap_.size(); }
  const Entry& top() const {
    FEDRL_CHECK(!heap_.empty());
    return heap_.front();
  }

  Entry pop() {
    FEDRL_CHECK(!heap_.empty());
    Entry out = std::move(heap_.front());
    if (heap_.size() > 1) {
      heap_.front() = std::move(heap_.back());
      heap_.pop_back();
      sift_down(0);
    } else {
      heap_.pop_back();
    }
    return out;
  }

  void reserve(std::size_t n) { heap_.reserve(n); }
  void clear() { heap_.clear(); }

 private:
  static bool before(const Entry& a, const Entry& b) {
    return a.time < b.time || (a.time == b.time && a.seq < b.seq);
  }
  void sift_up(std::size_t i) {
    Entry e = std::move(heap_[i]);
    while (i > 0) {
      const std::size_t parent = (i - 1) / 4;
      if (!before(e, heap_[parent])) break;
      heap_[i] = std::move(heap_[parent]);
      i = parent;
    }
    heap_[i] = std::move(e);
  }
  void sift_down(std::size_t i) {
    const std::size_t n = heap_.size();
    Entry e = std::move(heap_[i]);
    for (;;) {
      const std::size_t first = 4 * i + 1;
      if (first >= n) break;
      std::size_t best = first;
      const std::size_t last = first + 4 < n ? first + 4 : n;
      for (std::size_t c = first + 1; c < last; ++c)
        if (before(heap_[c], heap_[best])) best = c;
      if (!before(heap_[best], e)) break;
      heap_[i] = std::move(heap_[best]);
      i = best;
    }
    heap_[i] = std::move(e);
  }

  std::vector<Entry> heap_;
  std::uint64_t next_seq_ = 0;
};

}  // namespace fedrl
