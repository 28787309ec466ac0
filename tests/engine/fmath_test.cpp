// fedrl's elementary functions (engine/fmath.hpp): hand-worked values, special cases, and the
// largest error in ulps over each range against the x87 long-double functions (64-bit
// significand: their own error, about 1 ulp of long double, is 2^-11 of a double's ulp).
#include "engine/fmath.hpp"

#include <doctest/doctest.h>

#include <cfloat>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>

#include "engine/rng.hpp"

using namespace fedrl;

namespace {
// |f - ref| in ulps of the double nearest ref.
double ulps(double f, long double ref) {
  const double r = static_cast<double>(ref);
  if (r == 0.0) return f == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  const double a = std::fabs(r);
  const double ulp = std::nextafter(a, std::numeric_limits<double>::infinity()) - a;
  return static_cast<double>(std::fabs(static_cast<long double>(f) - ref) / ulp);
}

// The largest error over `count` points uniform in [lo, hi] and `count` log-uniform in
// magnitude over [tiny, |hi|] (both signs where lo < 0), from a fixed stream.
double max_ulps(const std::function<double(double)>& f,
                const std::function<long double(long double)>& ref, double lo, double hi,
                double tiny, int count) {
  Rng rng = Rng::stream(7, 0, "fmath-test");
  double worst = 0.0;
  for (int i = 0; i < count; ++i) {
    const double x = lo + (hi - lo) * rng.uniform();
    worst = std::max(worst, ulps(f(x), ref(x)));
    const double top = std::max(std::fabs(lo), std::fabs(hi));
    double m = std::exp(std::log(tiny) + (std::log(top) - std::log(tiny)) * rng.uniform());
    if (lo < 0 && rng.uniform() < 0.5) m = -m;
    if (m >= lo && m <= hi) worst = std::max(worst, ulps(f(m), ref(m)));
  }
  return worst;
}
}  // namespace

TEST_CASE("fmath: hand-worked values") {
  CHECK(fm::exp(0.0) == 1.0);
  // e = 2.71828182845904523536...: its nearest double is 2.7182818284590451; exp(1) is the next
  // one up, 0.86 ulp from e (within 1 ulp, not correctly rounded: the one such case here).
  CHECK(fm::exp(1.0) == 2.7182818284590455);
  CHECK(fm::exp(-1.0) == 0.36787944117144233);
  CHECK(fm::exp(std::log(2.0)) == doctest::Approx(2.0).epsilon(1e-15));
  CHECK(fm::log(1.0) == 0.0);
  CHECK(fm::log(2.0) == 0.6931471805599453);  // ln 2's nearest double
  CHECK(fm::log(10.0) == 2.302585092994046);
  CHECK(fm::log(0.5) == -0.6931471805599453);
  CHECK(fm::sin(0.0) == 0.0);
  CHECK(fm::sin(0.5) == 0.479425538604203);
  CHECK(fm::cos(0.0) == 1.0);
  CHECK(fm::cos(1.0) == 0.5403023058681398);
  CHECK(fm::sin(M_PI) == 1.2246467991473532e-16);  // sin of pi's double: pi - it, to 1 ulp
  CHECK(fm::cos(M_PI) == -1.0);
  CHECK(fm::tanh(0.5) == 0.46211715726000974);
  CHECK(fm::tanh(-30.0) == -1.0);
  CHECK(fm::powi(0.9, 0) == 1.0);
  CHECK(fm::powi(0.5, 10) == 0.0009765625);  // exact
  CHECK(fm::powi(3.0, 5) == 243.0);
}

TEST_CASE("fmath: special values") {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(fm::exp(inf) == inf);
  CHECK(fm::exp(-inf) == 0.0);
  CHECK(fm::exp(710.0) == inf);
  CHECK(fm::exp(-746.0) == 0.0);
  CHECK(fm::exp(-740.0) > 0.0);  // subnormal
  CHECK(std::isnan(fm::exp(nan)));
  CHECK(fm::log(0.0) == -inf);
  CHECK(std::isnan(fm::log(-1.0)));
  CHECK(fm::log(inf) == inf);
  CHECK(fm::log(DBL_TRUE_MIN) == doctest::Approx(-744.4400719213812).epsilon(1e-15));
  CHECK(std::isnan(fm::sin(inf)));
  CHECK(std::isnan(fm::cos(nan)));
  CHECK(fm::tanh(inf) == 1.0);
  CHECK(std::signbit(fm::tanh(-0.0)));
  CHECK(std::isnan(fm::fmod(1.0, 0.0)));
  CHECK(std::isnan(fm::fmod(inf, 1.0)));
}

TEST_CASE("fmath: fmod, llround and lround are exact, as C's") {
  Rng rng = Rng::stream(3, 0, "fmath-exact");
  for (int i = 0; i < 200000; ++i) {
    const double x = (rng.uniform() - 0.5) * std::exp(60.0 * rng.uniform());
    const double y = (rng.uniform() - 0.5) * std::exp(20.0 * rng.uniform());
    if (y != 0.0) REQUIRE(fm::fmod(x, y) == std::fmod(x, y));
    const double r = (rng.uniform() - 0.5) * 1e12;
    REQUIRE(fm::llround(r) == std::llround(r));
    const double half = std::floor(r) + 0.5;  // the ties
    REQUIRE(fm::llround(half) == std::llround(half));
  }
  CHECK(fm::llround(0.49999999999999994) == 0);
  CHECK(fm::llround(-2.5) == -3);
  CHECK(fm::lround(2.5) == 3);
  CHECK(fm::fmod(-7.0, 2.0) == -1.0);
  CHECK(fm::fmod(5.5, 1.5) == 1.0);
}

TEST_CASE("fmath: the largest error over each range, in ulps") {
  const int n = 400000;
  struct Row {
    const char* name;
    double worst, bound;
  };
  const Row rows[] = {
      {"exp [-745, 709.78]",
       max_ulps([](double x) { return fm::exp(x); }, [](long double x) { return expl(x); }, -708.0,
                709.78, 1e-300, n),
       1.0},
      {"exp [-1, 1]",
       max_ulps([](double x) { return fm::exp(x); }, [](long double x) { return expl(x); }, -1.0,
                1.0, 1e-20, n),
       1.0},
      {"log (0, 1e300]",
       max_ulps([](double x) { return fm::log(x); }, [](long double x) { return logl(x); }, 0.0,
                1e300, 1e-300, n),
       1.0},
      {"log [0.5, 2]",
       max_ulps([](double x) { return fm::log(x); }, [](long double x) { return logl(x); }, 0.5,
                2.0, 0.5, n),
       1.0},
      {"sin [-100, 100]",
       max_ulps([](double x) { return fm::sin(x); }, [](long double x) { return sinl(x); }, -100.0,
                100.0, 1e-300, n),
       1.0},
      {"cos [-100, 100]",
       max_ulps([](double x) { return fm::cos(x); }, [](long double x) { return cosl(x); }, -100.0,
                100.0, 1e-300, n),
       1.0},
      {"sin [-8e5, 8e5]",
       max_ulps([](double x) { return fm::sin(x); }, [](long double x) { return sinl(x); }, -8e5,
                8e5, 1.0, n),
       1.0},
      {"tanh [-25, 25]",
       max_ulps([](double x) { return fm::tanh(x); }, [](long double x) { return tanhl(x); }, -25.0,
                25.0, 1e-300, n),
       3.0},
      {"expm1 [-40, 40]",
       max_ulps([](double x) { return fm::expm1(x); }, [](long double x) { return expm1l(x); },
                -40.0, 40.0, 1e-300, n),
       3.0},
  };
  for (const Row& r : rows) {
    CAPTURE(std::string(r.name));
    std::printf("fmath %-20s max %.3f ulp\n", r.name, r.worst);
    CHECK(r.worst < r.bound);
  }
}
