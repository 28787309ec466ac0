// A value that is a constant or a distribution, drawn once per entity (a link, an agent's
// physical constant) from fedrl's own Rng:
//   "0.01" | "uniform(a,b)" | "normal(mean,sd)" | "lognormal(mu,sigma)" | "exp(mean)"
// Every value is >= 0 (normal draws are clamped at 0; lognormal is exp(normal(mu, sigma))), and
// the exact bounds of the draws are known (min_value, max_value), so that validation can refuse a
// distribution any of whose draws would be unusable.
#pragma once

#include <optional>
#include <string>

namespace fedrl {

class Rng;

// A finite number spanning all of `s` (no surrounding text); nullopt otherwise.
std::optional<double> parse_number(const std::string& s);
// `s` without its leading and trailing blanks (spaces, tabs).
std::string strip(const std::string& s);

struct Dist {
  enum class Kind { kConst, kUniform, kNormal, kLogNormal, kExp };
  Kind kind = Kind::kConst;
  double a = 0.0, b = 0.0;
  // A value >= 0 (constants draw nothing from `rng`).
  double draw(Rng& rng) const;
  // The smallest and the largest value draw() can return, from the exact bounds of Rng's draws
  // (a normal draw lies within Rng::normal_max() standard deviations of its mean; exp(mean) draws
  // 0 too): what validation checks, so that no draw is unusable (a zero bandwidth, a latency
  // beyond the clock).
  double min_value() const;
  double max_value() const;
};

// Parses the Dist syntax above; nullopt if `text` is not in it.
std::optional<Dist> parse_dist(const std::string& text);

}  // namespace fedrl
