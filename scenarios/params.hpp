// Scenario parameters: every key declared once (type, default, unit, one line of meaning,
// constraints), values read from TOML and `--set key=value`, validated with messages that name
// the file, line and key, what was expected and what was found.
#pragma once

#include <cstdint>
#include <map>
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
};

// Where a value came from, for messages.
struct ParamOrigin {
  std::string file;  // scenario path, or "--set"
  int line = 0;
};

// Builds a spec (the arguments in ParamSpec's order).
ParamSpec make_spec(std::string key, ParamType t, ParamValue def, std::string unit, std::string doc,
                    std::optional<double> min = std::nullopt,
                    std::optional<double> max = std::nullopt, std::vector<std::string> choices = {},
                    bool min_exclusive = false);
// Each area declares its own keys (one function and file per area).
void declare_network_params(std::vector<ParamSpec>& v);  // params_network.cpp
void declare_autonav_params(std::vector<ParamSpec>& v);  // params_autonav.cpp

// The declared keys, in reference order.
const std::vector<ParamSpec>& param_specs();
const ParamSpec* find_spec(const std::string& key);
// The declared key closest to `key` (edit distance), for "did you mean" messages.
std::string closest_key(const std::string& key);

// A resolved set of values: every declared key has one (the default unless set).
class ParamSet {
 public:
  ParamSet();  // all defaults

  // Reads a scenario file; throws InputError. Relative paths in the file are resolved later
  // against dir().
  static ParamSet from_file(const std::string& path);
  static ParamSet from_string(const std::string& toml_text, const std::string& file);
  // Applies "key=value" (value in TOML syntax; a bare word is a string); throws InputError naming
  // `origin` (--set, --seed, or a sweep file and line), which the value keeps.
  void apply_override(const std::string& assignment,
                      const ParamOrigin& origin = ParamOrigin{"--set", 0});
  void set(const std::string& key, ParamValue v, ParamOrigin origin);
  // Back to the declared default, as if never set.
  void reset(const std::string& key);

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
  // another process (scenarios/worker.hpp).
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

  // "key = value" lines in TOML syntax, every key (for summary.json and reruns).
  std::map<std::string, ParamValue> values() const { return values_; }

 private:
  std::map<std::string, ParamValue> values_;
  std::map<std::string, ParamOrigin> origins_;
  std::map<std::string, bool> set_;
  std::string file_;
  std::vector<std::string> overrides_;
};

std::string type_name(ParamType t);
// TOML rendering of a value ("12", "0.2", "\"adam\"", "[1, 2]").
std::string to_toml(const ParamValue& v);
// The reference printed by `fedrl explain`.
std::string explain_params();
// The same as a Markdown table (the README's scenario reference).
std::string explain_params_markdown();

}  // namespace fedrl
