#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/event_queue.hpp"
#include "engine/fingerprint.hpp"
#include "engine/rng.hpp"
#include "engine/simulation.hpp"
#include "engine/time.hpp"

using namespace fedrl;

TEST_CASE("time helpers convert exactly") {
  CHECK(milliseconds(3) == 3'000'000);
  CHECK(microseconds(7) == 7'000);
  CHECK(from_seconds(1.5) == 1'500'000'000);
  CHECK(from_seconds(0.25e-3) == 250'000);
  CHECK(to_seconds(2'500'000'000) == doctest::Approx(2.5));
}

TEST_CASE("the clock takes the seconds it can hold and refuses the rest") {
  // 9223372036 s is the largest accepted duration; 2^63 - 1 ns is 9223372036.854775807 s.
  CHECK(seconds_to_time(kClockMaxSeconds) == Time{9'223'372'036'000'000'000});
  CHECK_FALSE(seconds_to_time(9223372037.0));
  CHECK_FALSE(seconds_to_time(1e10));
  CHECK_FALSE(seconds_to_time(1e300));
  CHECK_FALSE(seconds_to_time(std::numeric_limits<double>::infinity()));
  CHECK_FALSE(seconds_to_time(std::numeric_limits<double>::quiet_NaN()));
  CHECK_THROWS_AS(from_seconds(1e10), ClockOverflow);
  // 0.5 ns is the smallest positive duration: it rounds to 1 ns, 0.4 ns to 0.
  CHECK(from_seconds(kClockMinPositiveSeconds) == 1);
  CHECK(from_seconds(4e-10) == 0);
  // Sums and products of times stop at the clock's end instead of wrapping around.
  CHECK(add_time(kTimeNever - 5, 4) == kTimeNever - 1);
  CHECK_THROWS_AS(add_time(kTimeNever - 5, 5), ClockOverflow);
  CHECK_THROWS_AS(add_time(kTimeNever - 5, kTimeNever), ClockOverflow);
  CHECK(mul_time(3, 4) == 12);
  CHECK(mul_time(from_seconds(1e9), 9) == Time{9'000'000'000'000'000'000});
  CHECK_THROWS_AS(mul_time(from_seconds(1e9), 10), ClockOverflow);
}

TEST_CASE("an event past the clock's end throws ClockOverflow, not a wrapped time") {
  Simulation sim;
  int ran = 0;
  sim.schedule_at(kTimeNever - 10, [&] {
    ++ran;
    sim.schedule_in(9, [&] { ++ran; });   // fits: kTimeNever - 1
    sim.schedule_in(10, [&] { ++ran; });  // would be kTimeNever itself
  });
  CHECK_THROWS_AS(sim.run(), ClockOverflow);
  CHECK(ran == 1);
  CHECK(sim.pending() == 1);  // the one that fits
}

TEST_CASE("the bounds of the normal and exponential draws") {
  // u1 = 1 - uniform() >= 2^-53: |normal()| <= sqrt(106 ln 2), exponential(1) <= 53 ln 2.
  CHECK(Rng::normal_max() == doctest::Approx(8.571674348652905).epsilon(1e-15));
  CHECK(Rng::exponential_max() == doctest::Approx(36.7368005696771).epsilon(1e-15));
  Rng r(5);
  double zmax = 0, emax = 0;
  for (int i = 0; i < 200000; ++i) {
    zmax = std::max(zmax, std::fabs(r.normal()));
    emax = std::max(emax, r.exponential(1.0));
  }
  CHECK(zmax <= Rng::normal_max());
  CHECK(emax <= Rng::exponential_max());
  CHECK(zmax > 4.0);  // the bound is not vacuous: 200000 draws reach past 4 sd
}

TEST_CASE("event queue pops by time, then by push order") {
  EventQueue<int> q;
  q.push(5, 0);
  q.push(1, 1);
  q.push(5, 2);
  q.push(3, 3);
  q.push(1, 4);
  std::vector<int> order;
  while (!q.empty()) order.push_back(q.pop().payload);
  CHECK(order == std::vector<int>{1, 4, 3, 0, 2});
}

TEST_CASE("event queue stays ordered under random pushes and pops") {
  EventQueue<int> q;
  Rng rng(3);
  Time last = -1;
  std::uint64_t last_seq = 0;
  for (int i = 0; i < 20000; ++i) {
    q.push(static_cast<Time>(rng.uniform_int(50)) + (last < 0 ? 0 : last), i);
    if (i % 3 == 0) {
      auto e = q.pop();
      if (e.time == last) CHECK(e.seq > last_seq);
      CHECK(e.time >= last);
      last = e.time;
      last_seq = e.seq;
    }
  }
}

TEST_CASE("event queue over many growing chunks: every event back once, in order, intact") {
  // 300,000 pending events fill about 600 blocks of 512: the pool's chunks grow from 4 blocks,
  // doubling to 128, and every block of every chunk is used. Twice, so the second pass reuses them.
  EventQueue<std::uint64_t> q;
  Rng rng(11);
  for (int pass = 0; pass < 2; ++pass) {
    const Time base = pass * 2'000'000;
    std::vector<std::pair<Time, std::uint64_t>> pushed;
    for (std::uint64_t i = 0; i < 300'000; ++i) {
      const Time t = base + static_cast<Time>(rng.uniform_int(1'000'000));
      q.push(t, i * 7 + 1);
      pushed.emplace_back(t, i * 7 + 1);
    }
    std::stable_sort(pushed.begin(), pushed.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::size_t mismatches = 0;
    for (const auto& [t, payload] : pushed) {
      const auto e = q.pop();
      if (e.time != t || e.payload != payload) ++mismatches;
    }
    CHECK(mismatches == 0);
    CHECK(q.empty());
  }
}

TEST_CASE("simultaneous events run in the order they were scheduled") {
  Simulation sim;
  std::vector<int> ran;
  for (int i = 0; i < 10; ++i) sim.schedule_at(100, [&ran, i] { ran.push_back(i); });
  sim.schedule_at(50, [&ran] { ran.push_back(-1); });
  sim.run();
  CHECK(ran == std::vector<int>{-1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  CHECK(sim.now() == 100);
}

TEST_CASE("events scheduled from a handler at the current time run after queued ones") {
  Simulation sim;
  std::vector<int> ran;
  sim.schedule_at(10, [&] {
    ran.push_back(1);
    sim.schedule_in(0, [&] { ran.push_back(3); });
  });
  sim.schedule_at(10, [&] { ran.push_back(2); });
  sim.run();
  CHECK(ran == std::vector<int>{1, 2, 3});
}

TEST_CASE("cancelled events do not run; stale ids are harmless") {
  Simulation sim;
  int a = 0, b = 0;
  EventId ia = sim.schedule_at(10, [&] { ++a; });
  sim.schedule_at(20, [&] { ++b; });
  CHECK(sim.pending() == 2);
  CHECK(sim.cancel(ia));
  CHECK_FALSE(sim.cancel(ia));
  CHECK(sim.pending() == 1);
  sim.run();
  CHECK(a == 0);
  CHECK(b == 1);
  CHECK(sim.events_executed() == 1);
  // The slot of the cancelled event is reused; the old id must not cancel the new event.
  int c = 0;
  sim.schedule_at(30, [&] { ++c; });
  sim.schedule_at(31, [&] { ++c; });
  CHECK_FALSE(sim.cancel(ia));
  sim.run();
  CHECK(c == 2);
}

TEST_CASE("run_until runs events at the boundary and moves the clock to it") {
  Simulation sim;
  std::vector<Time> at;
  for (Time t : {5, 10, 15}) sim.schedule_at(t, [&at, &sim] { at.push_back(sim.now()); });
  sim.run_until(10);
  CHECK(at == std::vector<Time>{5, 10});
  CHECK(sim.now() == 10);
  sim.run_until(12);
  CHECK(sim.now() == 12);
  CHECK(at.size() == 2);
  CHECK(sim.last_event_time() == 10);
  sim.run();
  CHECK(at == std::vector<Time>{5, 10, 15});
}

TEST_CASE("stop ends a run after the current handler") {
  Simulation sim;
  int n = 0;
  sim.schedule_at(1, [&] {
    ++n;
    sim.stop();
  });
  sim.schedule_at(2, [&] { ++n; });
  sim.run();
  CHECK(n == 1);
  CHECK(sim.now() == 1);
  sim.run();
  CHECK(n == 2);
}

namespace {
// A co-simulator that produces one event at a fixed time, as a network model would.
struct OneShot : CoSimulator {
  Time at;
  bool fired = false;
  std::vector<Time>* log;
  OneShot(Time t, std::vector<Time>* l) : at(t), log(l) {}
  void advance_until(Simulation& sim, Time limit) override {
    if (!fired && at <= limit) {
      fired = true;
      sim.schedule_at(at, [this, &sim] { log->push_back(sim.now()); });
    }
  }
  bool busy() const override { return !fired; }
};
}  // namespace

TEST_CASE("a co-simulator's events interleave with the queue in time order") {
  Simulation sim;
  std::vector<Time> log;
  OneShot cs(15, &log);
  sim.set_co_simulator(&cs);
  sim.schedule_at(10, [&] { log.push_back(sim.now()); });
  sim.schedule_at(20, [&] { log.push_back(sim.now()); });
  sim.run();
  CHECK(log == std::vector<Time>{10, 15, 20});
  // With an empty queue the kernel still drains a busy co-simulator.
  Simulation sim2;
  std::vector<Time> log2;
  OneShot cs2(42, &log2);
  sim2.set_co_simulator(&cs2);
  sim2.run();
  CHECK(log2 == std::vector<Time>{42});
}

TEST_CASE("random streams: pinned values") {
  // These values pin the generator, the stream derivation and our distributions. A change here
  // changes every run's results: update the golden files with it, deliberately.
  Rng r(12345);
  CHECK(r.next_u64() == 0xbe6a36374160d49bull);
  Rng s = Rng::stream(1, 0, "episodes");
  CHECK(s.next_u64() == 0xdb5a7b62d37a1ef6ull);
  Rng u = Rng::stream(7, 3, "eval");
  CHECK(u.uniform() == 0.71244132954502171);
  CHECK(u.normal() == 0.36229260918544837);
  CHECK(u.uniform_int(1000) == 758);
  const double w[3] = {0.2, 0.5, 0.3};
  CHECK(u.categorical(w, 3) == 2);
  CHECK(u.categorical(w, 3) == 1);
  CHECK(u.categorical(w, 3) == 1);
  CHECK(u.exponential(2.0) == 1.0057117235868276);
}

TEST_CASE("streams are independent of other entities and purposes") {
  // Drawing from (or creating) other streams never changes a stream's values.
  Rng a1 = Rng::stream(99, 4, "episodes");
  std::vector<std::uint64_t> alone;
  for (int i = 0; i < 16; ++i) alone.push_back(a1.next_u64());
  std::vector<Rng> others;
  for (int e = 0; e < 50; ++e) others.push_back(Rng::stream(99, e == 4 ? 1000 : e, "episodes"));
  for (auto& o : others) o.next_u64();
  Rng a2 = Rng::stream(99, 4, "episodes");
  for (int i = 0; i < 16; ++i) CHECK(a2.next_u64() == alone[i]);
  // Different entity, purpose or root: different streams.
  CHECK(Rng::stream(99, 5, "episodes").next_u64() != alone[0]);
  CHECK(Rng::stream(99, 4, "eval").next_u64() != alone[0]);
  CHECK(Rng::stream(98, 4, "episodes").next_u64() != alone[0]);
}

TEST_CASE("distributions have the right moments and ranges") {
  Rng r(5);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0, se = 0;
  std::vector<int> counts(3, 0), ints(7, 0);
  const double w[3] = {1.0, 0.0, 3.0};
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    CHECK((u >= 0.0 && u < 1.0));
    su += u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
    se += r.exponential(3.0);
    ++counts[r.categorical(w, 3)];
    ++ints[r.uniform_int(7)];
  }
  CHECK(su / n == doctest::Approx(0.5).epsilon(0.01));
  CHECK(std::abs(sn / n) < 0.01);
  CHECK(sn2 / n == doctest::Approx(1.0).epsilon(0.02));
  CHECK(se / n == doctest::Approx(3.0).epsilon(0.02));
  CHECK(counts[1] == 0);  // zero weight is never drawn
  CHECK(static_cast<double>(counts[2]) / n == doctest::Approx(0.75).epsilon(0.02));
  for (int c : ints) CHECK(static_cast<double>(c) / n == doctest::Approx(1.0 / 7).epsilon(0.03));
}

TEST_CASE("fingerprint: order and bit patterns matter, equal streams agree") {
  Fingerprint a, b, c, d;
  a.add_u64(1);
  a.add_u64(2);
  b.add_u64(1);
  b.add_u64(2);
  c.add_u64(2);
  c.add_u64(1);
  CHECK(a.hex() == b.hex());
  CHECK(a.hex() != c.hex());
  CHECK(a.hex().size() == 32);
  d.add_double(0.0);
  Fingerprint e;
  e.add_double(-0.0);
  CHECK(d.hex() != e.hex());
}

TEST_CASE("trace records feed the fingerprint") {
  Simulation s1, s2;
  const auto k1 = s1.trace().kind("x");
  const auto k2 = s2.trace().kind("x");
  s1.trace().record(5, k1, 1, 2, 3);
  s2.trace().record(5, k2, 1, 2, 4);
  CHECK(s1.trace().fingerprint().hex() != s2.trace().fingerprint().hex());
  CHECK(s1.trace().kind("x") == k1);
}

TEST_CASE("event queue matches a reference ordering under peeks and late-but-valid pushes") {
  // Reference: a sorted vector of (time, seq). The queue must pop exactly in that order, also
  // when a peek at top() is followed by pushes between the last popped time and that top.
  for (int trial = 0; trial < 50; ++trial) {
    Rng r(static_cast<std::uint64_t>(trial));
    EventQueue<int> q;
    std::vector<std::pair<Time, std::uint64_t>> ref;
    Time now = 0;
    auto push = [&](Time t) { ref.emplace_back(t, q.push(t, 0)); };
    for (int i = 0; i < 8; ++i) push(static_cast<Time>(r.uniform_int(1000)));
    for (int step = 0; step < 3000 && !q.empty(); ++step) {
      if (r.uniform() < 0.3) {
        const Time peek = q.top().time;
        if (peek > now + 1) push(now + static_cast<Time>(r.uniform_int(peek - now)));
      }
      auto it = std::min_element(ref.begin(), ref.end());
      const auto e = q.pop();
      REQUIRE(e.time == it->first);
      REQUIRE(e.seq == it->second);
      ref.erase(it);
      now = e.time;
      const int k = static_cast<int>(r.uniform_int(3));
      for (int j = 0; j < k; ++j)
        push(now + (r.uniform() < 0.4 ? 0 : static_cast<Time>(r.uniform_int(1u << 20))));
    }
  }
}

TEST_CASE("run_until followed by a schedule before the next queued event") {
  Simulation sim;
  std::vector<int> ran;
  sim.schedule_at(100, [&] { ran.push_back(100); });
  sim.run_until(40);
  sim.schedule_at(60, [&] { ran.push_back(60); });
  sim.schedule_at(50, [&] { ran.push_back(50); });
  sim.run();
  CHECK(ran == std::vector<int>{50, 60, 100});
}
