#include "engine/fmath.hpp"

#include <bit>
#include <limits>

namespace fedrl::fm {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }
double from_bits(std::uint64_t b) { return std::bit_cast<double>(b); }
double fabs(double x) { return from_bits(bits(x) & ~(std::uint64_t{1} << 63)); }
bool is_nan(double x) { return x != x; }
double copysign(double mag, double sign) {
  return from_bits((bits(mag) & ~(std::uint64_t{1} << 63)) |
                   (bits(sign) & (std::uint64_t{1} << 63)));
}

// 2^k for k in [-1022, 1023].
double two_to(int k) { return from_bits(static_cast<std::uint64_t>(k + 1023) << 52); }

// y * 2^k for any k in [-1100, 1100], with one rounding only where the result is subnormal.
double scale(double y, int k) {
  if (k > 1023) return y * two_to(1023) * two_to(k - 1023);
  if (k < -1021) return y * two_to(k + 1000) * two_to(-1000);  // (-1000 + k + 1000 = k)
  return y * two_to(k);
}

// ln 2 in two parts: the high part has 32 significant bits, so k * kLn2Hi is exact for |k| < 2^20.
constexpr double kLn2Hi = 6.93147180369123816490e-01;
constexpr double kLn2Lo = 1.90821492927058770002e-10;
constexpr double kInvLn2 = 1.44269504088896338700e+00;

// exp's polynomial: R(r) = r - r^2 (P1 + r^2 (P2 + ...)) approximates r (e^r + 1) / (e^r - 1) - 2
// on |r| <= ln2 / 2 (Remez, error below 2^-59).
constexpr double kP1 = 1.66666666666666019037e-01;
constexpr double kP2 = -2.77777777770155933842e-03;
constexpr double kP3 = 6.61375632143793436117e-05;
constexpr double kP4 = -1.65339022054652515390e-06;
constexpr double kP5 = 4.13813679705723846039e-08;

// log's polynomial in s = f / (2 + f): log(1 + f) = 2s + s R(s^2), R(z) = Lg1 z + Lg2 z^2 + ...
constexpr double kLg1 = 6.666666666666735130e-01;
constexpr double kLg2 = 3.999999999940941908e-01;
constexpr double kLg3 = 2.857142874366239149e-01;
constexpr double kLg4 = 2.222219843214978396e-01;
constexpr double kLg5 = 1.818357216161805012e-01;
constexpr double kLg6 = 1.531383769920937332e-01;
constexpr double kLg7 = 1.479819860511658591e-01;

// sin and cos kernels on [-pi/4, pi/4].
constexpr double kS1 = -1.66666666666666324348e-01;
constexpr double kS2 = 8.33333333332248946124e-03;
constexpr double kS3 = -1.98412698298579493134e-04;
constexpr double kS4 = 2.75573137070700676789e-06;
constexpr double kS5 = -2.50507602534068634195e-08;
constexpr double kS6 = 1.58969099521155010221e-10;
constexpr double kC1 = 4.16666666666666019037e-02;
constexpr double kC2 = -1.38888888888741095749e-03;
constexpr double kC3 = 2.48015872894767294178e-05;
constexpr double kC4 = -2.75573143513906633035e-07;
constexpr double kC5 = 2.08757232129817482790e-09;
constexpr double kC6 = -1.13596475577881948265e-11;

// pi/2 = p1 + p2 + p3 + p3t: three parts of 33 bits (n * part exact for |n| < 2^20) and a tail.
constexpr double kInvPio2 = 6.36619772367581382433e-01;
constexpr double kPio2_1 = 1.57079632673412561417e+00;
constexpr double kPio2_2 = 6.07710050630396597660e-11;
constexpr double kPio2_3 = 2.02226624871116645580e-21;
constexpr double kPio2_3t = 8.47842766036889956997e-32;

// a + b = s + e exactly, s = a + b rounded (Knuth's TwoSum, any magnitudes).
double two_sum(double a, double b, double& e) {
  const double s = a + b;
  const double bb = s - a;
  e = (a - (s - bb)) + (b - bb);
  return s;
}

// sin(x + y) for |x + y| <= pi/4, y the tail of x (|y| < ulp(x) / 2).
double ksin(double x, double y) {
  const double z = x * x, v = z * x;
  const double r = kS2 + z * (kS3 + z * (kS4 + z * (kS5 + z * kS6)));
  return x - ((z * (0.5 * y - v * r) - y) - v * kS1);
}

// cos(x + y) for |x + y| <= pi/4.
double kcos(double x, double y) {
  const double z = x * x;
  const double r = z * (kC1 + z * (kC2 + z * (kC3 + z * (kC4 + z * (kC5 + z * kC6)))));
  const double hz = 0.5 * z, w = 1.0 - hz;
  return w + (((1.0 - w) - hz) + (z * r - x * y));
}

// x = n pi/2 + (y0 + y1), |y0 + y1| <= pi/4 (about), for finite x; returns n mod 4. Exact to
// about 2^-100 relative for |x| < 2^19 pi/2 (n * each 33-bit part of pi/2 is exact for
// |n| < 2^20); beyond, deterministic but less and less accurate.
int reduce(double x, double& y0, double& y1) {
  if (fabs(x) <= 7.85398163397448278999e-01) {  // pi/4: nothing to reduce
    y0 = x;
    y1 = 0.0;
    return 0;
  }
  const double q = x * kInvPio2;
  double fn = 0.0;
  int quadrant = 0;
  if (fabs(q) < 4.503599627370496e15) {  // 2^52: round half away from zero
    const auto n = static_cast<std::int64_t>(q + (q < 0 ? -0.5 : 0.5));
    fn = static_cast<double>(n);
    quadrant = static_cast<int>(n & 3);
  } else {  // already an integer
    fn = q;
    quadrant = static_cast<int>(fmod(fabs(q), 4.0));
    if (q < 0) quadrant = (4 - quadrant) & 3;
  }
  // x - n (p1 + p2 + p3 + p3t), pi/2 split so that n * p1, n * p2, n * p3 are exact: the first
  // difference is exact (Sterbenz), the next two are kept with their rounding errors (TwoSum).
  const double a = x - fn * kPio2_1;
  double e1 = 0.0, e2 = 0.0;
  const double s1 = two_sum(a, -(fn * kPio2_2), e1);
  const double s2 = two_sum(s1, -(fn * kPio2_3), e2);
  const double tail = (e1 + e2) - fn * kPio2_3t;
  y0 = s2 + tail;
  y1 = (s2 - y0) + tail;
  return quadrant;
}

}  // namespace

double exp(double x) {
  if (is_nan(x)) return x;
  if (x > 7.09782712893383973096e+02) return kInf;
  if (x < -7.45133219101941108420e+02) return 0.0;
  const double ax = fabs(x);
  if (ax < 3.725290298461914e-09) return 1.0 + x;  // 2^-28: e^x = 1 + x to within half an ulp
  double hi = 0.0, lo = 0.0;
  int k = 0;
  if (ax > 3.46573590279972654709e-01) {  // ln2 / 2: reduce x = k ln2 + r
    k = static_cast<int>(x * kInvLn2 + (x < 0 ? -0.5 : 0.5));
    hi = x - k * kLn2Hi;
    lo = k * kLn2Lo;
  } else {
    hi = x;
  }
  const double r = hi - lo;
  const double t = r * r;
  const double c = r - t * (kP1 + t * (kP2 + t * (kP3 + t * (kP4 + t * kP5))));
  const double y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
  return k == 0 ? y : scale(y, k);
}

double log(double x) {
  if (is_nan(x) || x < 0.0) return kNaN;
  if (x == 0.0) return -kInf;
  if (x == kInf) return x;
  int k = 0;
  std::uint64_t b = bits(x);
  if (b < (std::uint64_t{1} << 52)) {  // subnormal: scale into the normal range
    x *= 1.8014398509481984e16;        // 2^54
    k = -54;
    b = bits(x);
  }
  k += static_cast<int>(b >> 52) - 1023;
  // m in [1, 2) with x's significand, then in [sqrt(2)/2, sqrt(2)).
  double m = from_bits((b & ((std::uint64_t{1} << 52) - 1)) | (std::uint64_t{1023} << 52));
  if (m > 1.41421356237309504880) {
    m *= 0.5;
    ++k;
  }
  const double f = m - 1.0;  // exact (Sterbenz)
  const double s = f / (2.0 + f);
  const double z = s * s, w = z * z;
  const double t1 = w * (kLg2 + w * (kLg4 + w * kLg6));
  const double t2 = z * (kLg1 + w * (kLg3 + w * (kLg5 + w * kLg7)));
  const double r = t2 + t1;
  const double hfsq = 0.5 * f * f;
  const double dk = k;
  if (k == 0) return f - (hfsq - s * (hfsq + r));
  return dk * kLn2Hi - ((hfsq - (s * (hfsq + r) + dk * kLn2Lo)) - f);
}

double sin(double x) {
  if (is_nan(x) || fabs(x) == kInf) return kNaN;
  double y0 = 0.0, y1 = 0.0;
  switch (reduce(x, y0, y1)) {
    case 0:
      return ksin(y0, y1);
    case 1:
      return kcos(y0, y1);
    case 2:
      return -ksin(y0, y1);
    default:
      return -kcos(y0, y1);
  }
}

double cos(double x) {
  if (is_nan(x) || fabs(x) == kInf) return kNaN;
  double y0 = 0.0, y1 = 0.0;
  switch (reduce(x, y0, y1)) {
    case 0:
      return kcos(y0, y1);
    case 1:
      return -ksin(y0, y1);
    case 2:
      return -kcos(y0, y1);
    default:
      return ksin(y0, y1);
  }
}

double tan(double x) { return sin(x) / cos(x); }

double expm1(double x) {
  if (is_nan(x)) return x;
  const double ax = fabs(x);
  if (ax < 5.551115123125783e-17) return x;  // 2^-54
  if (ax >= 0.5) return exp(x) - 1.0;        // no cancellation to speak of
  // Kahan: with u = e^x rounded, (u - 1) x / log(u) cancels u's rounding error to first order.
  const double u = exp(x);
  if (u == 1.0) return x;
  const double um1 = u - 1.0;
  return um1 * x / log(u);
}

double tanh(double x) {
  if (is_nan(x)) return x;
  const double ax = fabs(x);
  if (ax > 22.0) return copysign(1.0, x);    // 1 - tanh(22) < 2^-63
  if (ax < 3.725290298461914e-09) return x;  // 2^-28: tanh x = x to within half an ulp
  if (ax >= 1.0) {
    const double t = expm1(2.0 * ax);
    return copysign(1.0 - 2.0 / (t + 2.0), x);
  }
  const double t = expm1(-2.0 * ax);
  return copysign(-t / (t + 2.0), x);
}

double powi(double b, std::int64_t n) {
  double result = 1.0;
  while (n > 0) {
    if (n & 1) result *= b;
    n >>= 1;
    if (n > 0) b *= b;
  }
  return result;
}

double fmod(double x, double y) {
  if (is_nan(x) || is_nan(y) || fabs(x) == kInf || y == 0.0) return kNaN;
  double ax = fabs(x);
  const double ay = fabs(y);
  if (ay == kInf || ax < ay) return x;
  // Subtract the largest ay * 2^j <= ax until ax < ay; each subtraction is exact (Sterbenz: the
  // two are within a factor 2) and so is the result.
  while (ax >= ay) {
    double t = ay;
    while (t <= ax * 0.5) t *= 2.0;  // t <= ax < 2t (ax * 0.5 is exact except far below 1)
    ax -= t;
  }
  return copysign(ax, x);
}

}  // namespace fedrl::fm
