// fedrl's own elementary functions, so that a result does not depend on the platform's libm (whose
// last bits differ between glibc versions and between C libraries). Each is written with IEEE
// double +, -, *, / and comparisons only (no fused multiply-add: the build turns contraction off),
// so every conforming compiler and standard library gives the same bits. sqrt stays the
// platform's: IEEE 754 defines it exactly (correctly rounded).
//
// Methods: exp, log, sin, cos follow the classic argument reductions of Cody and Waite and the
// minimax polynomials published with Sun's fdlibm (the constants are the polynomials'
// coefficients); tanh and expm1 are built on them; fmod, llround and lround are exact.
// Accuracy, measured by tests/engine/fmath_test.cpp against the x87 long-double functions
// (64-bit significand) at 800,000 points per range (uniform and log-uniform in magnitude), in
// units in the last place of the double result:
//   exp    [-708, 709.78]   0.86 ulp      log    (0, 1e300]        0.74 ulp
//   sin    [-100, 100]      0.75 ulp      cos    [-100, 100]       0.75 ulp
//   sin    [-8e5, 8e5]      0.75 ulp      (beyond 2^19 pi/2 the reduction loses accuracy, not
//                                          determinism)
//   tanh   [-25, 25]        2.9 ulp       expm1  [-40, 40]         1.9 ulp
// powi's error grows with log2(n) roundings; fmod, llround and lround are exact.
#pragma once

#include <cstdint>

namespace fedrl::fm {

double exp(double x);
double expm1(double x);  // exp(x) - 1, accurate near 0
double log(double x);
double sin(double x);
double cos(double x);
double tan(double x);  // sin(x) / cos(x)
double tanh(double x);
// b^n for an integer n >= 0 by repeated squaring (Adam's bias correction beta^t).
double powi(double b, std::int64_t n);
// x - n y with n = trunc(x / y), exactly (IEEE fmod); NaN for y = 0 or x infinite.
double fmod(double x, double y);
// Round half away from zero (C's llround / lround), exactly; x must fit the result type. (x - t
// is exact: t is x truncated, within 1 of it, or x itself beyond 2^52.)
inline long long llround(double x) {
  const auto t = static_cast<long long>(x);  // toward zero
  const double d = x - static_cast<double>(t);
  if (d >= 0.5) return t + 1;
  if (d <= -0.5) return t - 1;
  return t;
}
inline long lround(double x) { return static_cast<long>(llround(x)); }

}  // namespace fedrl::fm
