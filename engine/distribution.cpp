#include "engine/distribution.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "engine/rng.hpp"

namespace fedrl {

std::optional<double> parse_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string strip(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

namespace {
// "name(x,y,...)" -> the numbers; nullopt if malformed or `name` differs.
std::optional<std::vector<double>> call_args(const std::string& s, const std::string& name) {
  if (s.size() < name.size() + 2 || s.compare(0, name.size(), name) != 0) return std::nullopt;
  if (s[name.size()] != '(' || s.back() != ')') return std::nullopt;
  const std::string inner = s.substr(name.size() + 1, s.size() - name.size() - 2);
  std::vector<double> out;
  std::size_t pos = 0;
  for (;;) {
    const auto comma = inner.find(',', pos);
    auto v = parse_number(strip(inner.substr(pos, comma - pos)));
    if (!v) return std::nullopt;
    out.push_back(*v);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}
}  // namespace

double Dist::draw(Rng& rng) const {
  switch (kind) {
    case Kind::kConst:
      return a;
    case Kind::kUniform:
      return rng.uniform(a, b);
    case Kind::kNormal:
      return std::max(0.0, rng.normal(a, b));
    case Kind::kLogNormal:
      return std::exp(rng.normal(a, b));
    case Kind::kExp:
      return rng.exponential(a);
  }
  return a;
}

double Dist::min_value() const {
  switch (kind) {
    case Kind::kConst:
    case Kind::kUniform:
      return a;
    case Kind::kNormal:
      return std::max(0.0, a - b * Rng::normal_max());
    case Kind::kLogNormal:
      return std::exp(a - b * Rng::normal_max());
    case Kind::kExp:
      return 0.0;
  }
  return a;
}

double Dist::max_value() const {
  switch (kind) {
    case Kind::kConst:
      return a;
    case Kind::kUniform:
      return b;
    case Kind::kNormal:
      return std::max(0.0, a + b * Rng::normal_max());
    case Kind::kLogNormal:
      return std::exp(a + b * Rng::normal_max());
    case Kind::kExp:
      return a * Rng::exponential_max();
  }
  return a;
}

std::optional<Dist> parse_dist(const std::string& text) {
  const std::string s = strip(text);
  Dist d;
  if (auto v = parse_number(s)) {
    if (*v < 0) return std::nullopt;
    d.a = *v;
    return d;
  }
  struct Form {
    const char* name;
    Dist::Kind kind;
    std::size_t arity;
  };
  static const Form forms[] = {{"uniform", Dist::Kind::kUniform, 2},
                               {"normal", Dist::Kind::kNormal, 2},
                               {"lognormal", Dist::Kind::kLogNormal, 2},
                               {"exp", Dist::Kind::kExp, 1}};
  for (const Form& f : forms) {
    auto args = call_args(s, f.name);
    if (!args || args->size() != f.arity) continue;
    d.kind = f.kind;
    d.a = (*args)[0];
    d.b = f.arity > 1 ? (*args)[1] : 0.0;
    if (d.kind == Dist::Kind::kUniform && !(0 <= d.a && d.a <= d.b)) return std::nullopt;
    if ((d.kind == Dist::Kind::kNormal || d.kind == Dist::Kind::kLogNormal) && d.b < 0)
      return std::nullopt;
    if (d.kind == Dist::Kind::kExp && !(d.a > 0)) return std::nullopt;
    return d;
  }
  return std::nullopt;
}

}  // namespace fedrl
