#include "engine/params.hpp"

#include <fmt/core.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>
#include <set>

#include "engine/files.hpp"
#include "engine/input_error.hpp"
#include "engine/time.hpp"

namespace fedrl {

namespace {
using IL = std::vector<std::int64_t>;
using DL = std::vector<double>;
using SL = std::vector<std::string>;
}  // namespace

ParamSpec make_spec(std::string key, ParamType t, ParamValue def, std::string unit, std::string doc,
                    std::optional<double> min, std::optional<double> max,
                    std::vector<std::string> choices, bool min_exclusive) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = t;
  s.def = std::move(def);
  s.unit = std::move(unit);
  s.doc = std::move(doc);
  s.min = min;
  s.max = max;
  s.choices = std::move(choices);
  s.min_exclusive = min_exclusive;
  return s;
}

namespace {
// Shortest text that reads back to the same double, always with a '.', 'e', "inf" or "nan".
std::string num(double d) {
  std::string s = fmt::format("{}", d);                        // shortest round-trip
  if (s.find_first_of(".en") == std::string::npos) s += ".0";  // a float, not an integer
  return s;
}

// A TOML basic string: quotes and backslashes escaped, and line breaks and tabs, so that a value
// reads back and a message stays on one line.
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '\n') {
      o += "\\n";
    } else if (c == '\r') {
      o += "\\r";
    } else if (c == '\t') {
      o += "\\t";
    } else {
      if (c == '"' || c == '\\') o += '\\';
      o += c;
    }
  }
  return o + "\"";
}

}  // namespace

std::string expected_text(const ParamSpec& s) {
  std::string base;
  switch (s.type) {
    case ParamType::kBool:
      base = "true or false";
      break;
    case ParamType::kInt:
      base = "an integer";
      break;
    case ParamType::kDouble:
      base = "a finite number";
      break;
    case ParamType::kString:
      base = "a string";
      break;
    case ParamType::kIntList:
      base = "an integer or an array of integers";
      break;
    case ParamType::kDoubleList:
      base = "a number or an array of numbers";
      break;
    case ParamType::kStringList:
      base = s.numbers_as_text ? "a number, a string or an array of them"
                               : "a string or an array of strings";
      break;
  }
  const bool is_int = s.type == ParamType::kInt || s.type == ParamType::kIntList;
  auto bound = [&](double d) {
    return is_int ? fmt::format("{}", static_cast<std::int64_t>(d)) : fmt::format("{}", d);
  };
  if (s.min && s.max)
    base += " in [" + bound(*s.min) + ", " + bound(*s.max) + "]";
  else if (s.min)
    base += (s.min_exclusive ? " > " : " >= ") + bound(*s.min);
  else if (s.max)
    base += " <= " + bound(*s.max);
  if (!s.choices.empty()) {
    base += " (one of";
    for (std::size_t i = 0; i < s.choices.size(); ++i)
      base += (i ? ", " : " ") + quoted(s.choices[i]);
    base += ")";
  }
  return base;
}

namespace {
std::string describe_node(const toml::node& n) {
  if (auto v = n.as_integer()) return fmt::format("{} (an integer)", v->get());
  if (auto v = n.as_floating_point()) return num(v->get()) + " (a number)";
  if (auto v = n.as_boolean()) return std::string(v->get() ? "true" : "false") + " (a boolean)";
  if (auto v = n.as_string()) return quoted(v->get()) + " (a string)";
  if (n.is_array()) return "an array";
  if (n.is_table()) return "a table";
  return "a date or time";
}

// Converts one TOML scalar to the spec's element type; nullopt-equivalent via bool return.
bool scalar_to_double(const toml::node& n, double& out) {
  if (auto v = n.as_integer()) {
    out = static_cast<double>(v->get());
    return true;
  }
  if (auto v = n.as_floating_point()) {
    out = v->get();
    return true;
  }
  return false;
}

void check_number(const ParamSpec& s, double d, const std::string& file, int line,
                  const std::string& found) {
  const bool ok = std::isfinite(d) && (!s.min || (s.min_exclusive ? d > *s.min : d >= *s.min)) &&
                  (!s.max || d <= *s.max);
  if (!ok) throw InputError(input_message(file, line, s.key, expected_text(s), found));
}

void check_choice(const ParamSpec& s, const std::string& v, const std::string& file, int line) {
  if (s.choices.empty()) return;
  if (std::find(s.choices.begin(), s.choices.end(), v) == s.choices.end())
    throw InputError(input_message(file, line, s.key, expected_text(s), quoted(v)));
}

// The value of node n for spec s, validated; throws InputError naming file and line.
ParamValue convert(const ParamSpec& s, const toml::node& n, const std::string& file, int line) {
  auto bad = [&]() -> InputError {
    return InputError(input_message(file, line, s.key, expected_text(s), describe_node(n)));
  };
  auto elements = [&](auto&& each) {
    if (auto arr = n.as_array()) {
      for (std::size_t i = 0; i < arr->size(); ++i) each(*arr->get(i));
    } else {
      each(n);
    }
  };
  switch (s.type) {
    case ParamType::kBool:
      if (auto v = n.as_boolean()) return v->get();
      throw bad();
    case ParamType::kInt: {
      auto v = n.as_integer();
      if (!v) throw bad();
      check_number(s, static_cast<double>(v->get()), file, line, describe_node(n));
      return v->get();
    }
    case ParamType::kDouble: {
      double d;
      if (!scalar_to_double(n, d)) throw bad();
      check_number(s, d, file, line, describe_node(n));
      return d;
    }
    case ParamType::kString: {
      auto v = n.as_string();
      if (!v) throw bad();
      check_choice(s, v->get(), file, line);
      return v->get();
    }
    case ParamType::kIntList: {
      IL out;
      elements([&](const toml::node& e) {
        auto v = e.as_integer();
        if (!v)
          throw InputError(input_message(file, line, s.key, expected_text(s), describe_node(e)));
        check_number(s, static_cast<double>(v->get()), file, line, describe_node(e));
        out.push_back(v->get());
      });
      return out;
    }
    case ParamType::kDoubleList: {
      DL out;
      elements([&](const toml::node& e) {
        double d;
        if (!scalar_to_double(e, d))
          throw InputError(input_message(file, line, s.key, expected_text(s), describe_node(e)));
        check_number(s, d, file, line, describe_node(e));
        out.push_back(d);
      });
      return out;
    }
    case ParamType::kStringList: {
      SL out;
      elements([&](const toml::node& e) {
        auto v = e.as_string();
        double d;
        if (!v && s.numbers_as_text && scalar_to_double(e, d)) {
          out.push_back(e.is_integer() ? fmt::format("{}", e.as_integer()->get()) : num(d));
          return;
        }
        if (!v)
          throw InputError(input_message(file, line, s.key, expected_text(s), describe_node(e)));
        check_choice(s, v->get(), file, line);
        out.push_back(v->get());
      });
      return out;
    }
  }
  throw bad();
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

void unknown_key(const ParamTable& table, const std::string& key, const std::string& file,
                 int line) {
  throw InputError(input_message(file, line, key,
                                 "a declared key (did you mean '" + table.closest(key) + "'?)",
                                 "an unknown key"));
}

void read_table(const toml::table& t, const std::string& prefix, ParamSet& out,
                const std::string& file) {
  const ParamTable& table = out.table();
  for (auto&& [k, node] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const int line = static_cast<int>(node.source().begin.line);
    if (const auto* sub = node.as_table()) {
      // A table is a section only if some declared key lives under it.
      if (!table.is_section(key))
        throw InputError(
            input_message(file, line, "[" + key + "]",
                          "a declared section (did you mean [" + table.closest_section(key) + "]?)",
                          "an unknown section"));
      read_table(*sub, key, out, file);
      continue;
    }
    const ParamSpec* s = table.find(key);
    if (s == nullptr) unknown_key(table, key, file, line);
    out.set(key, convert(*s, node, file, line), ParamOrigin{file, line});
  }
}

bool same_declaration(const ParamSpec& a, const ParamSpec& b) {
  return a.type == b.type && a.def == b.def && a.unit == b.unit && a.doc == b.doc &&
         a.min == b.min && a.max == b.max && a.min_exclusive == b.min_exclusive &&
         a.choices == b.choices && a.numbers_as_text == b.numbers_as_text;
}
}  // namespace

// What every key of a kind accepts beyond its declaration, so that validation knows each key's
// real range:
// - an int key is held in a C++ int (32 bits): at most 2147483647, except the `wide` ones;
// - a duration (unit "s") enters the nanosecond clock (engine/time.hpp): at most
//   kClockMaxSeconds, and one that must be > 0 at least 1 ns (kClockMinPositiveSeconds).
ParamTable::ParamTable(ParamSpecs specs, const std::vector<std::string>& wide) {
  for (ParamSpec& s : specs) {
    const auto [it, fresh] = index_.try_emplace(s.key, specs_.size());
    if (!fresh) {
      if (!same_declaration(specs_[it->second], s))
        throw std::logic_error("parameter " + s.key + " declared twice, differently");
      continue;
    }
    const bool is_int = s.type == ParamType::kInt || s.type == ParamType::kIntList;
    const bool is_wide = std::find(wide.begin(), wide.end(), s.key) != wide.end();
    if (is_int && !s.max && !is_wide) s.max = static_cast<double>(std::numeric_limits<int>::max());
    const bool is_number = s.type == ParamType::kDouble || s.type == ParamType::kDoubleList;
    if (is_number && s.unit == "s") {
      if (!s.max) s.max = kClockMaxSeconds;
      if (s.min && *s.min == 0.0 && s.min_exclusive) {
        s.min = kClockMinPositiveSeconds;
        s.min_exclusive = false;
      }
    }
    specs_.push_back(std::move(s));
  }
}

const ParamSpec* ParamTable::find(const std::string& key) const {
  const auto it = index_.find(key);
  return it == index_.end() ? nullptr : &specs_[it->second];
}

std::string ParamTable::closest(const std::string& key) const {
  std::string best;
  std::size_t best_d = ~std::size_t{0};
  for (const auto& s : specs_) {
    // Compare against the whole key and against its last component.
    std::size_t d = edit_distance(key, s.key);
    const auto dot = s.key.find('.');
    const auto kdot = key.find('.');
    if (kdot == std::string::npos && dot != std::string::npos)
      d = std::min(d, edit_distance(key, s.key.substr(dot + 1)) + 1);
    if (d < best_d) {
      best_d = d;
      best = s.key;
    }
  }
  return best;
}

bool ParamTable::is_section(const std::string& prefix) const {
  return std::any_of(specs_.begin(), specs_.end(),
                     [&](const ParamSpec& s) { return s.key.rfind(prefix + ".", 0) == 0; });
}

std::string ParamTable::closest_section(const std::string& prefix) const {
  std::string best;
  std::size_t best_d = ~std::size_t{0};
  for (const auto& s : specs_) {
    const std::string sec = s.key.substr(0, s.key.find('.'));
    const std::size_t d = edit_distance(prefix, sec);
    if (d < best_d) {
      best_d = d;
      best = sec;
    }
  }
  return best;
}

ParamSet::ParamSet(std::shared_ptr<const ParamTable> table) : table_(std::move(table)) {
  for (const auto& s : table_->specs()) {
    values_[s.key] = s.def;
    origins_[s.key] = ParamOrigin{"default", 0};
    set_[s.key] = false;
  }
}

ParamSet ParamSet::from_file(std::shared_ptr<const ParamTable> table, const std::string& path) {
  return from_string(std::move(table), read_input_file(path, "a scenario file"), path);
}

ParamSet ParamSet::from_string(std::shared_ptr<const ParamTable> table, const std::string& text,
                               const std::string& file) {
  ParamSet out(std::move(table));
  out.file_ = file;
  toml::table t;
  try {
    t = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw InputError(
        fmt::format("{}:{}: TOML syntax error: {}", file, e.source().begin.line, e.description()));
  }
  read_table(t, "", out, file);
  return out;
}

void ParamSet::apply_override(const std::string& assignment, const ParamOrigin& origin) {
  const std::string& file = origin.file;
  const int line = origin.line;
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(input_message(file, line, "", "key=value", quoted(assignment)));
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  const ParamSpec* s = table_->find(key);
  if (s == nullptr) unknown_key(*table_, key, file, line);
  toml::table t;
  try {
    t = toml::parse(std::string_view("v = " + text), std::string_view(file));
  } catch (const toml::parse_error&) {
    // A bare word is a string; it is one word: a line break means a second assignment slipped in.
    if (text.find_first_of("\n\r") != std::string::npos)
      throw InputError(input_message(file, line, key,
                                     "one value (TOML syntax, or a bare word on one line)",
                                     quoted(text) + " (a line break in the value)"));
    t = toml::table{};
    t.insert("v", text);
  }
  // "v = 1\nrun.seed = 2" parses as two keys: only one value may follow "key=".
  if (t.size() != 1)
    throw InputError(input_message(file, line, key, "one value (TOML syntax, or a bare word)",
                                   quoted(text) + " (more than one value)"));
  set(key, convert(*s, *t.get("v"), file, line), origin);
  overrides_.push_back(assignment);
}

void ParamSet::set(const std::string& key, ParamValue v, ParamOrigin origin) {
  values_[key] = std::move(v);
  origins_[key] = std::move(origin);
  set_[key] = true;
}

void ParamSet::reset(const std::string& key) {
  const ParamSpec* s = table_->find(key);
  if (s == nullptr) throw std::logic_error("undeclared parameter " + key);
  values_[key] = s->def;
  origins_[key] = ParamOrigin{"default", 0};
  set_[key] = false;
}

const ParamValue& ParamSet::value(const std::string& k) const {
  auto it = values_.find(k);
  if (it == values_.end()) throw std::logic_error("undeclared parameter " + k);
  return it->second;
}
const ParamOrigin& ParamSet::origin(const std::string& k) const { return origins_.at(k); }
bool ParamSet::is_set(const std::string& k) const { return set_.at(k); }
bool ParamSet::get_bool(const std::string& k) const { return std::get<bool>(value(k)); }
std::int64_t ParamSet::get_int(const std::string& k) const {
  return std::get<std::int64_t>(value(k));
}
double ParamSet::get_double(const std::string& k) const { return std::get<double>(value(k)); }
const std::string& ParamSet::get_string(const std::string& k) const {
  return std::get<std::string>(value(k));
}
const IL& ParamSet::get_int_list(const std::string& k) const { return std::get<IL>(value(k)); }
const DL& ParamSet::get_double_list(const std::string& k) const { return std::get<DL>(value(k)); }
const SL& ParamSet::get_string_list(const std::string& k) const { return std::get<SL>(value(k)); }

std::string ParamSet::dir() const {
  const auto slash = file_.find_last_of('/');
  return slash == std::string::npos ? "." : file_.substr(0, slash);
}

std::string ParamSet::resolve_path(const std::string& path) const {
  return !path.empty() && path[0] == '/' ? path : dir() + "/" + path;
}

std::string ParamSet::location(const std::string& k) const {
  const ParamOrigin& o = origin(k);
  return o.file == "default" && !file_.empty() ? file_ : input_location(o.file, o.line);
}

void ParamSet::fail(const std::string& k, const std::string& expected,
                    const std::string& found) const {
  const bool by_default = origin(k).file == "default" && !file_.empty();
  throw InputError(fmt::format("{}: {}: expected {}, found {}{}", location(k), k, expected, found,
                               by_default ? " (the default)" : ""));
}

std::string type_name(ParamType t) {
  switch (t) {
    case ParamType::kBool:
      return "bool";
    case ParamType::kInt:
      return "int";
    case ParamType::kDouble:
      return "float";
    case ParamType::kString:
      return "string";
    case ParamType::kIntList:
      return "int list";
    case ParamType::kDoubleList:
      return "float list";
    case ParamType::kStringList:
      return "string list";
  }
  return "?";
}

namespace {
struct TomlRender {
  std::string operator()(bool b) const { return b ? "true" : "false"; }
  std::string operator()(std::int64_t i) const { return std::to_string(i); }
  std::string operator()(double d) const { return num(d); }
  std::string operator()(const std::string& s) const { return quoted(s); }
  template <class T>
  std::string operator()(const std::vector<T>& l) const {
    std::string o = "[";
    for (std::size_t i = 0; i < l.size(); ++i) o += (i ? ", " : "") + (*this)(l[i]);
    return o + "]";
  }
};
}  // namespace

std::string to_toml(const ParamValue& v) { return std::visit(TomlRender{}, v); }

}  // namespace fedrl
