// Broken invariants are bugs: FEDRL_CHECK aborts with both values. Bad user input is not
// handled here (see scenarios/input_error.hpp).
#pragma once

#include <fmt/core.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace fedrl::detail {
[[noreturn]] inline void check_failed(const char* file, int line, const std::string& what) {
  fmt::print(stderr, "fedrl: internal check failed at {}:{}: {}\n", file, line, what);
  std::abort();
}
template <class A, class B>
std::string describe(const char* expr, const A& a, const B& b) {
  return fmt::format("{} ({} vs {})", expr, a, b);
}
}  // namespace fedrl::detail

#define FEDRL_CHECK(cond) \
  ((cond) ? (void)0 : ::fedrl::detail::check_failed(__FILE__, __LINE__, #cond))
#define FEDRL_CHECK_OP(a, op, b)               \
  (((a)op(b)) ? (void)0                        \
              : ::fedrl::detail::check_failed( \
                    __FILE__, __LINE__, ::fedrl::detail::describe(#a " " #op " " #b, (a), (b))))
#define FEDRL_CHECK_EQ(a, b) FEDRL_CHECK_OP(a, ==, b)
#define FEDRL_CHECK_LE(a, b) FEDRL_CHECK_OP(a, <=, b)
#define FEDRL_CHECK_LT(a, b) FEDRL_CHECK_OP(a, <, b)
#define FEDRL_CHECK_GE(a, b) FEDRL_CHECK_OP(a, >=, b)
