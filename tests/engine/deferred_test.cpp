// Deferred work, reserved places in the event order, and the worker pool (engine/simulation.hpp,
// engine/workers.hpp): what lets a round's episodes run on several threads with the runs of one.
#include <doctest/doctest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/event_queue.hpp"
#include "engine/simulation.hpp"
#include "engine/workers.hpp"

using namespace fedrl;

TEST_CASE("a reserved place: the event runs where one scheduled at reserve() time would") {
  Simulation sim;
  std::vector<std::string> ran;
  sim.schedule_at(5, [&] { ran.push_back("a"); });
  const Ticket t = sim.reserve();
  sim.schedule_at(5, [&] { ran.push_back("b"); });
  sim.schedule_at(3, [&] {
    ran.push_back("first");
    // Scheduled now, but in the place taken before "b": it runs between "a" and "b".
    sim.schedule_reserved(t, 5, [&] { ran.push_back("reserved"); });
  });
  sim.run();
  CHECK(ran == std::vector<std::string>{"first", "a", "reserved", "b"});
}

TEST_CASE("a reserved place at the current time goes among the events still queued then") {
  // Time 7 holds x, y, z; x runs and puts the event reserved before y at time 7: it runs next.
  Simulation sim;
  std::vector<std::string> ran;
  Ticket t;
  sim.schedule_at(7, [&] {
    ran.push_back("x");
    sim.schedule_reserved(t, 7, [&] { ran.push_back("r"); });
  });
  t = sim.reserve();
  sim.schedule_at(7, [&] { ran.push_back("y"); });
  sim.schedule_at(7, [&] { ran.push_back("z"); });
  sim.run();
  CHECK(ran == std::vector<std::string>{"x", "r", "y", "z"});
}

TEST_CASE("a reserved place later than the last pop goes in at its time") {
  // (A place earlier than the last pop is a bug: FEDRL_CHECK, which aborts.)
  EventQueue<int> q;
  const std::uint64_t seq = q.reserve_seq();
  q.push(2, 0);
  q.push(3, 2);
  CHECK(q.pop().payload == 0);
  q.push_reserved(3, seq, 1);  // at time 3, before the event pushed after the reservation
  CHECK(q.pop().payload == 1);
  CHECK(q.pop().payload == 2);
}

TEST_CASE("the queue keeps reserved places in order in every bucket") {
  // Reserve a place per event, push them back in reverse: they pop in the reserved order.
  EventQueue<int> q;
  std::vector<std::uint64_t> seqs;
  for (int i = 0; i < 40; ++i) seqs.push_back(q.reserve_seq());
  for (int i = 39; i >= 0; --i) q.push_reserved(100 + (i % 4) * 1000, seqs[i], i);
  std::vector<int> got;
  while (!q.empty()) got.push_back(q.pop().payload);
  std::vector<int> want;
  for (int t = 0; t < 4; ++t)
    for (int i = t; i < 40; i += 4) want.push_back(i);
  CHECK(got == want);
}

namespace {
// A handler's deferred job that records when its work and its follow-up ran.
void defer_logged(Simulation& sim, std::vector<std::string>& log, const std::string& name) {
  sim.defer([] {}, [&log, name] { log.push_back(name); });
}
}  // namespace

TEST_CASE("deferred jobs complete before the first event scheduled after them") {
  Simulation sim;
  std::vector<std::string> log;
  // r1 and r2 were queued before anything was deferred: both run before the jobs complete; c was
  // scheduled by r1 after its job was deferred: the jobs complete before it.
  sim.schedule_at(1, [&] {
    log.push_back("r1");
    defer_logged(sim, log, "job1");
    sim.schedule_at(1, [&] { log.push_back("c"); });
  });
  sim.schedule_at(1, [&] {
    log.push_back("r2");
    defer_logged(sim, log, "job2");
  });
  sim.schedule_at(2, [&] { log.push_back("later"); });
  sim.run();
  CHECK(log == std::vector<std::string>{"r1", "r2", "job1", "job2", "c", "later"});
}

TEST_CASE("deferred jobs complete before a later time, at complete_deferred, and at the end") {
  Simulation sim;
  std::vector<std::string> log;
  sim.schedule_at(1, [&] { defer_logged(sim, log, "j1"); });
  sim.schedule_at(5, [&] {
    log.push_back("t5");
    defer_logged(sim, log, "j5");
    sim.complete_deferred();
    log.push_back("after complete");
    defer_logged(sim, log, "j5b");
  });
  sim.run();
  CHECK(log == std::vector<std::string>{"j1", "t5", "j5", "after complete", "j5b"});
  CHECK_FALSE(sim.has_deferred());
  // run_until leaves none behind either.
  sim.schedule_at(9, [&] { defer_logged(sim, log, "j9"); });
  sim.run_until(9);
  CHECK(log.back() == "j9");
}

TEST_CASE("deferred work runs on the workers; follow-ups in deferral order on the caller") {
  for (int workers : {1, 2, 3}) {
    CAPTURE(workers);
    Simulation sim;
    sim.set_workers(workers);
    CHECK(sim.workers() == workers);
    constexpr int kJobs = 1000;
    std::vector<long> value(kJobs, 0);
    std::vector<int> order;
    std::atomic<int> worked{0};
    sim.schedule_at(3, [&] {
      for (int i = 0; i < kJobs; ++i)
        sim.defer(
            [&value, &worked, i] {
              long x = i;
              for (int r = 0; r < 1000; ++r) x = (x * 7 + 3) % 1000003;
              value[static_cast<std::size_t>(i)] = x;
              ++worked;
            },
            [&order, &value, &sim, i] {
              CHECK(sim.now() == 3);
              CHECK(value[static_cast<std::size_t>(i)] != 0);  // its work ran before
              order.push_back(i);
            });
    });
    sim.run();
    CHECK(worked == kJobs);
    std::vector<int> want(kJobs);
    for (int i = 0; i < kJobs; ++i) want[static_cast<std::size_t>(i)] = i;
    CHECK(order == want);
  }
}

TEST_CASE("a failing deferred job surfaces after the jobs before it carried their results in") {
  Simulation sim;
  sim.set_workers(2);
  std::vector<int> then_ran;
  sim.schedule_at(1, [&] {
    for (int i = 0; i < 100; ++i)
      sim.defer(
          [i] {
            if (i == 60 || i == 80) throw std::runtime_error("job " + std::to_string(i));
          },
          [&then_ran, i] { then_ran.push_back(i); });
  });
  std::string what;
  try {
    sim.run();
  } catch (const std::runtime_error& e) {
    what = e.what();
  }
  CHECK(what == "job 60");  // the first in deferral order, whichever thread failed first
  REQUIRE(then_ran.size() == 60);
  CHECK(then_ran.back() == 59);
}

TEST_CASE("the worker pool calls every index once, on any number of threads") {
  for (int threads : {1, 2, 4}) {
    WorkerPool pool(threads);
    CHECK(pool.threads() == threads);
    for (std::size_t n : {0u, 1u, 31u, 32u, 33u, 1000u}) {
      for (std::size_t grain : {1u, 32u}) {
        CAPTURE(threads);
        CAPTURE(n);
        CAPTURE(grain);
        std::vector<std::atomic<int>> hits(n);
        pool.for_each(
            n, [&](std::size_t i) { ++hits[i]; }, grain);
        int wrong = 0;
        for (auto& h : hits) wrong += h != 1;
        CHECK(wrong == 0);
      }
    }
  }
  // null pool: the caller's loop
  std::vector<int> seen;
  for_each(nullptr, 4, [&](std::size_t i) { seen.push_back(static_cast<int>(i)); });
  CHECK(seen == std::vector<int>{0, 1, 2, 3});
}
