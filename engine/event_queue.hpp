// A min-priority queue of plain-data events ordered by (time, sequence number). The sequence
// number is assigned at push time, so events at equal times pop in the order they were pushed.
//
// A radix heap with 4-bit digits: simulated time never runs backwards, so keys are monotone and
// an element only ever moves to lower buckets (at most 16 times): pushes are O(1), pops
// amortised O(log16 T) with sequential memory access. Bucket 0 holds the elements at the current
// minimum time, in sequence order; bucket 1 + 16 L + d holds the times whose highest digit
// differing from the reference `last_` is digit L, with value d there. Buckets other than 0 are
// chains of fixed-size blocks from a pool owned by the queue, so moving elements between buckets
// never reallocates or copies a growing array, and freed blocks are reused. The pool grows by
// chunks mapped with MAP_POPULATE (growing from 48 kB to 1.5 MB): one kernel call pre-faults a
// chunk instead of a page fault per page on first touch. Payloads are plain data (trivially
// copyable). A push earlier than the current bucket reference (possible after a peek at top()
// followed by a schedule between the last popped time and that minimum) goes to a small binary heap
// `early_`. Pushing a time earlier than the last popped time is a bug (checked).
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include "engine/check.hpp"
#include "engine/time.hpp"

namespace fedrl {

template <class Payload>
class EventQueue {
  static_assert(std::is_trivially_copyable_v<Payload>, "events carry plain data");

 public:
  EventQueue() = default;
  EventQueue(const EventQueue&) = delete;
  EventQueue& operator=(const EventQueue&) = delete;
  ~EventQueue() {
    for (const auto& [c, blocks] : chunks_) munmap(c, blocks * sizeof(Block));
  }

  struct Entry {
    Time time;
    std::uint64_t seq;
    Payload payload;
  };

  // Returns the sequence number given to the event.
  std::uint64_t push(Time time, Payload payload) {
    FEDRL_CHECK_GE(time, popped_);
    const std::uint64_t seq = next_seq_++;
    ++size_;
    if (time < last_) {
      early_.push_back(Entry{time, seq, std::move(payload)});
      std::push_heap(early_.begin(), early_.end(), later);
    } else {
      put(Entry{time, seq, std::move(payload)});
    }
    return seq;
  }

  // The sequence number the next push would get, taken now for an event pushed later with
  // push_reserved: it then sits among equal-time events where a push made now would have.
  std::uint64_t reserve_seq() { return next_seq_++; }
  // Pushes an event with a number from reserve_seq(). It must not be earlier, in (time, seq)
  // order, than the last popped event (checked).
  void push_reserved(Time time, std::uint64_t seq, Payload payload) {
    FEDRL_CHECK_LT(seq, next_seq_);
    FEDRL_CHECK(time > popped_ || (time == popped_ && (!any_popped_ || seq > popped_seq_)));
    ++size_;
    Entry e{time, seq, std::move(payload)};
    if (time < last_) {
      early_.push_back(e);
      std::push_heap(early_.begin(), early_.end(), later);
    } else if (bucket_of(time) != 0) {
      put(std::move(e));  // refill() sorts what reaches bucket 0
    } else {
      // Bucket 0 holds the current minimum time in seq order: insert in place.
      auto at = std::upper_bound(zero_.begin() + static_cast<std::ptrdiff_t>(head_), zero_.end(),
                                 seq, [](std::uint64_t s, const Entry& x) { return s < x.seq; });
      zero_.insert(at, e);
    }
  }

  // The sequence number the next push will get (without taking it).
  std::uint64_t next_seq() const { return next_seq_; }

  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }

  // The next entry; may reorganise buckets (not the order of events).
  const Entry& top() {
    FEDRL_CHECK(size_ > 0);
    if (!early_.empty()) return early_.front();
    refill();
    return zero_[head_];
  }

  Entry pop() {
    FEDRL_CHECK(size_ > 0);
    --size_;
    if (!early_.empty()) {
      std::pop_heap(early_.begin(), early_.end(), later);
      Entry e = std::move(early_.back());
      early_.pop_back();
      popped_ = e.time;
      popped_seq_ = e.seq;
      any_popped_ = true;
      return e;
    }
    refill();
    Entry e = std::move(zero_[head_++]);
    popped_ = e.time;
    popped_seq_ = e.seq;
    any_popped_ = true;
    return e;
  }

  // Pre-allocates blocks for n entries.
  void reserve(std::size_t n) {
    while (free_blocks_.size() * kBlock < n) grow();
  }

 private:
  static constexpr int kDigitBits = 4;
  static constexpr int kDigits = 1 << kDigitBits;
  static constexpr int kBuckets = 1 + (64 / kDigitBits) * kDigits;
  static constexpr int kWords = (kBuckets + 63) / 64;
  static bool later(const Entry& a, const Entry& b) {
    return a.time > b.time || (a.time == b.time && a.seq > b.seq);
  }
  int bucket_of(Time t) const {
    const std::uint64_t x = static_cast<std::uint64_t>(t) ^ static_cast<std::uint64_t>(last_);
    if (x == 0) return 0;
    const int level = (63 - std::countl_zero(x)) / kDigitBits;
    const int digit =
        static_cast<int>((static_cast<std::uint64_t>(t) >> (level * kDigitBits)) & (kDigits - 1));
    return 1 + level * kDigits + digit;
  }
  static constexpr std::uint32_t kBlock = 512;  // entries per block
  struct Block {
    Entry e[kBlock];
  };
  struct Bucket {
    std::vector<std::uint32_t> blocks;  // indices into pool_
    std::uint32_t fill = kBlock;        // entries used in the last block
  };

  // Blocks per mapped chunk: the first chunks are small (a short run does not pre-fault 1.5 MB
  // it never uses), then each doubles up to kChunk (1.5 MB).
  static constexpr std::size_t kFirstChunk = 4, kChunk = 128;

  std::uint32_t take_block() {
    if (free_blocks_.empty()) grow();
    const std::uint32_t b = free_blocks_.back();
    free_blocks_.pop_back();
    return b;
  }
  void grow() {
    const std::size_t n =
        chunks_.empty() ? kFirstChunk : std::min(kChunk, 2 * chunks_.back().second);
    void* m = mmap(nullptr, n * sizeof(Block), PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
    FEDRL_CHECK(m != MAP_FAILED);
    chunks_.emplace_back(m, n);
    Block* blocks = static_cast<Block*>(m);
    for (std::size_t i = n; i-- > 0;) {  // handed out in address order
      pool_.push_back(&blocks[i]);
      free_blocks_.push_back(static_cast<std::uint32_t>(pool_.size() - 1));
    }
  }
  void put(Entry&& e) {
    const int b = bucket_of(e.time);
    if (b == 0) {
      zero_.push_back(std::move(e));
      return;
    }
    Bucket& bk = buckets_[b];
    if (bk.fill == kBlock) {
      bk.blocks.push_back(take_block());
      bk.fill = 0;
    }
    pool_[bk.blocks.back()]->e[bk.fill++] = std::move(e);
    used_[b / 64] |= std::uint64_t{1} << (b % 64);
  }
  // Calls f on every entry of bucket bk.
  template <class F>
  void for_each(Bucket& bk, F&& f) {
    for (std::size_t i = 0; i < bk.blocks.size(); ++i) {
      Block& blk = *pool_[bk.blocks[i]];
      const std::uint32_t n = i + 1 == bk.blocks.size() ? bk.fill : kBlock;
      for (std::uint32_t j = 0; j < n; ++j) f(blk.e[j]);
    }
  }
  // Ensures zero_ holds the entries at the minimum time (in sequence order).
  void refill() {
    if (head_ < zero_.size()) return;
    zero_.clear();
    head_ = 0;
    int b = -1;
    for (int w = 0; w < kWords && b < 0; ++w)
      if (used_[w] != 0) b = w * 64 + std::countr_zero(used_[w]);
    FEDRL_CHECK(b > 0);  // size_ > 0 and early_ empty: some bucket is non-empty
    Bucket& src = buckets_[b];
    Time mn = kTimeNever;
    for_each(src, [&](const Entry& e) { mn = std::min(mn, e.time); });
    last_ = mn;
    used_[b / 64] &= ~(std::uint64_t{1} << (b % 64));
    std::vector<std::uint32_t> blocks;
    blocks.swap(src.blocks);
    const std::uint32_t fill = src.fill;
    src.fill = kBlock;
    // Every entry goes to a lower bucket: it shares src's digits with the new reference. A block
    // is released as soon as it is emptied, so the moves reuse it.
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      Block& blk = *pool_[blocks[i]];
      const std::uint32_t n = i + 1 == blocks.size() ? fill : kBlock;
      for (std::uint32_t j = 0; j < n; ++j) put(std::move(blk.e[j]));
      free_blocks_.push_back(blocks[i]);
    }
    // Entries reaching bucket 0 came from one bucket in arbitrary order: restore seq order.
    std::sort(zero_.begin(), zero_.end(),
              [](const Entry& x, const Entry& y) { return x.seq < y.seq; });
  }

  std::array<Bucket, kBuckets> buckets_;  // bucket 0 unused: zero_ holds it
  std::vector<Entry> zero_;
  std::vector<Block*> pool_;                           // every block, by index
  std::vector<std::pair<void*, std::size_t>> chunks_;  // mappings and their blocks (destructor)
  std::vector<std::uint32_t> free_blocks_;
  std::array<std::uint64_t, kWords> used_{};  // bit b: bucket b may be non-empty
  std::vector<Entry> early_;
  std::size_t head_ = 0;  // next entry of bucket 0
  std::size_t size_ = 0;
  Time last_ = 0;                 // the bucket reference: a lower bound of every bucketed time
  Time popped_ = 0;               // the time of the last popped entry
  std::uint64_t popped_seq_ = 0;  // and its seq
  bool any_popped_ = false;
  std::uint64_t next_seq_ = 0;
};

}  // namespace fedrl
