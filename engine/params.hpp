// Typed parameters: keys declared once (type, default, unit, one line of meaning, constraints) in
// a ParamTable, values read from TOML and `--set key=value`, validated with messages that name the
// file, line and key, what was expected and what was found. The engine knows no key: every layer
// declares its own (a component in its own file, engine/registry.hpp), and the scenario layer
// gathers them into the table of a scenario file (scenarios/params.hpp).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace fedrl {

enum class ParamType { kBool, kInt, kDouble, kString, kIntList, kDoubleList, kStringList };

using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<std::int64_t>,
                                std::vector<double>, std::vector<std::string>>;

struct ParamSpec {
  std::string key;  // dotted: "federation.n_agents"
  ParamType type;
  ParamValue def;
  std::string unit;  // "" if none
  std::string doc;   // one line of meaning
  std::optional<double> min;
  std::optional<double> max;
  bool min_exclusive = false;
  std::vector<std::string> choices;  // for strings (and string lists): the allowed values
  // String lists of values that may be numbers or texts (a distribution, "uniform(a,b)"): a
  // number given in TOML is taken as its text (0.5 -> "0.5").
  bool numbers_as_text = false;
};

// Builds a spec (the arguments in ParamSpec's order).
ParamSpec make_spec(std::string key, ParamType t, ParamValue def, std::string unit, std::string doc,
                    std::optional<double> min = std::nullopt,
                    std::optional<double> max = std::nullopt, std::vector<std::string> choices = {},
                    bool min_exclusive = false);
using ParamSpecs = std::vector<ParamSpec>;

// Where a value came from, for messages.
struct ParamOrigin {
  std::string file;  // scenario path, or "--set"
  int line = 0;
};

// The declared keys, in reference order. Every key accepts, beyond its declaration, what its kind
// can hold: an int key a C++ int (at most 2147483647) unless it is one of `wide` (64 bits: seeds),
// a duration (unit "s") what the nanosecond clock holds (engine/time.hpp). A key declared twice
// (by two components that share it) must be declared alike; the first declaration's place counts.
class ParamTable {
 public:
  explicit ParamTable(ParamSpecs specs, const std::vector<std::string>& wide = {});
  const ParamSpecs& specs() const { return specs_; }
  const ParamSpec* find(const std::string& key) const;  // null if undeclared
  // The declared key closest to `key` (edit distance), for "did you mean" messages.
  std::string closest(const std::string& key) const;
  // Whether some declared key lives under the section `prefix` ("network", "autonav").
  bool is_section(const std::string& prefix) const;
  // The section closest to `prefix`.
  std::string closest_section(const std::string& prefix) const;

 private:
  ParamSpecs specs_;
  std::map<std::string, std::size_t> index_;
};

// A resolved set of values over a table: every declared key has one (the default unless set).
class ParamSet {
 public:
  // All defaults.
  explicit ParamSet(std::shared_ptr<const ParamTable> table);

  // Reads a scenario file; throws InputError. Relative paths in the file are resolved later
  // against dir().
  static ParamSet from_file(std::shared_ptr<const ParamTable> table, const std::string& path);
  static ParamSet from_string(std::shared_ptr<const ParamTable> table, const std::string& toml_text,
                              const std::string& file);
  // Applies "key=value" (value in TOML syntax; a bare word is a string); throws InputError naming
  // `origin` (--set, --seed, or a sweep file and line), which the value keeps.
  void apply_override(const std::string& assignment,
                      const ParamOrigin& origin = ParamOrigin{"--set", 0});
  void set(const std::string& key, ParamValue v, ParamOrigin origin = ParamOrigin{"set", 0});
  // Back to the declared default, as if never set.
  void reset(const std::string& key);

  const ParamTable& table() const { return *table_; }
  // The same values under `table`, a newer table of the same keys whose accepted values include
  // these (a component added at run time widens a key's choices: scenarios/params.hpp).
  void rebind(std::shared_ptr<const ParamTable> table) { table_ = std::move(table); }
  bool get_bool(const std::string& k) const;
  std::int64_t get_int(const std::string& k) const;
  double get_double(const std::string& k) const;
  const std::string& get_string(const std::string& k) const;
  const std::vector<std::int64_t>& get_int_list(const std::string& k) const;
  const std::vector<double>& get_double_list(const std::string& k) const;
  const std::vector<std::string>& get_string_list(const std::string& k) const;
  const ParamValue& value(const std::string& k) const;
  const ParamOrigin& origin(const std::string& k) const;
  bool is_set(const std::string& k) const;  // given in the file or by --set

  const std::string& file() const { return file_; }
  // The "key=value" overrides applied so far, in order: with file(), what rebuilds this set in
  // another process (experiments/worker.hpp).
  const std::vector<std::string>& overrides() const { return overrides_; }
  // Directory of the scenario file ("." if none).
  std::string dir() const;
  // A path as a scenario key gives it: absolute, or relative to dir().
  std::string resolve_path(const std::string& path) const;

  // Where key k's value came from: "FILE:LINE", "--set", or for a key left at its default the
  // scenario file that left it so.
  std::string location(const std::string& k) const;
  // A message for key k's value (uses its origin): "FILE:LINE: KEY: expected ..., found ...";
  // a key left at its default names the scenario file (no line) and says so.
  [[noreturn]] void fail(const std::string& k, const std::string& expected,
                         const std::string& found) const;

  // Every key's value (for summary.json and reruns).
  const std::map<std::string, ParamValue>& values() const { return values_; }

 private:
  std::shared_ptr<const ParamTable> table_;
  std::map<std::string, ParamValue> values_;
  std::map<std::string, ParamOrigin> origins_;
  std::map<std::string, bool> set_;
  std::string file_;
  std::vector<std::string> overrides_;
};

std::string type_name(ParamType t);
// TOML rendering of a value ("12", "0.2", "\"adam\"", "[1, 2]").
std::string to_toml(const ParamValue& v);
// What a key accepts, in words ("an integer in [1, 2147483647]", "a string (one of ...)").
std::string expected_text(const ParamSpec& s);

// A per-entity list (one value for all, or exactly `n` values) expanded to n values; any other
// length fails naming `key` and `what` one value is for ("agent", "adversary").
template <class T>
std::vector<T> per_entity(const ParamSet& p, const std::string& key, const std::vector<T>& v,
                          std::size_t n, const std::string& what) {
  if (v.size() == 1) return std::vector<T>(n, v.front());
  if (v.size() == n) return v;
  p.fail(key, "1 value or " + std::to_string(n) + " values (one per " + what + ")",
         std::to_string(v.size()) + " values");
}

}  // namespace fedrl
