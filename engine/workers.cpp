#include "engine/workers.hpp"

#include <algorithm>
#include <atomic>

#include "engine/check.hpp"

namespace fedrl {
WorkerPool::WorkerPool(int threads) : threads_(threads) { FEDRL_CHECK_GE(threads, 1); }

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    quit_ = true;
  }
  start_.notify_all();
  for (std::thread& t : team_) t.join();
}

void WorkerPool::work() {
  for (;;) {
    const std::size_t begin = next_.fetch_add(grain_, std::memory_order_relaxed);
    if (begin >= n_) return;
    const std::size_t end = std::min(n_, begin + grain_);
    for (std::size_t i = begin; i < end; ++i) (*f_)(i);
  }
}

void WorkerPool::serve(std::uint64_t seen) {
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      start_.wait(lock, [&] { return quit_ || generation_ != seen; });
      if (quit_) return;
      seen = generation_;
    }
    work();
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (--busy_ == 0) done_.notify_one();
    }
  }
}

void WorkerPool::for_each(std::size_t n, const std::function<void(std::size_t)>& f,
                          std::size_t grain) {
  FEDRL_CHECK_GE(grain, 1u);
  if (threads_ == 1 || n <= grain) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  while (static_cast<int>(team_.size()) + 1 < threads_)
    team_.emplace_back([this, g = generation_] { serve(g); });
  {
    std::lock_guard<std::mutex> lock(mu_);
    f_ = &f;
    n_ = n;
    grain_ = grain;
    next_.store(0, std::memory_order_relaxed);
    busy_ = static_cast<int>(team_.size());
    ++generation_;
  }
  start_.notify_all();
  work();
  std::unique_lock<std::mutex> lock(mu_);
  done_.wait(lock, [&] { return busy_ == 0; });
  f_ = nullptr;
}

int hardware_threads() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void for_each(WorkerPool* pool, std::size_t n, const std::function<void(std::size_t)>& f,
              std::size_t grain) {
  if (pool != nullptr) {
    pool->for_each(n, f, grain);
    return;
  }
  for (std::size_t i = 0; i < n; ++i) f(i);
}

}  // namespace fedrl
