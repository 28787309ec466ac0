// A fixed team of threads for data-parallel loops: for_each(n, f) calls f(i) once for every i
// in [0, n), on the team and the calling thread, and returns when every call has returned. The
// calls may run in any order and at once: f(i) must touch only what belongs to i. Nothing about
// the results depends on the number of threads (the caller merges them in index order).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace fedrl {

class WorkerPool {
 public:
  // threads >= 1 (the caller counts as one: threads - 1 are started, at the first loop that
  // needs them, so that a run whose loops are all short starts none).
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return threads_; }
  // f must not throw (catch inside and hand the exception back by index). The threads take
  // `grain` consecutive indices at a time; n <= grain runs on the caller alone.
  void for_each(std::size_t n, const std::function<void(std::size_t)>& f, std::size_t grain = 32);

 private:
  void work();                     // one round of grabbing chunks of the current loop
  void serve(std::uint64_t seen);  // a team member's life; seen: the loop before its first

  int threads_;
  std::vector<std::thread> team_;
  std::mutex mu_;
  std::condition_variable start_, done_;
  std::uint64_t generation_ = 0;  // one per loop
  int busy_ = 0;                  // team members still in the current loop
  bool quit_ = false;
  const std::function<void(std::size_t)>* f_ = nullptr;
  std::size_t n_ = 0, grain_ = 1;
  std::atomic<std::size_t> next_{0};
};

// The number of cores (at least 1): the default number of threads.
int hardware_threads();

// pool->for_each(n, f, grain), or the loop on this thread if pool is null.
void for_each(WorkerPool* pool, std::size_t n, const std::function<void(std::size_t)>& f,
              std::size_t grain = 32);

}  // namespace fedrl
