#include "experiments/sweep_plan.hpp"

#include <fmt/core.h>
#include <fmt/ostream.h>
#include <toml++/toml.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "engine/files.hpp"
#include "engine/input_error.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

namespace {

// TOML text of a value node (what `--set key=TEXT` accepts). Tables and dates are rendered too,
// so that validation refuses them with the key's expected type instead of reading "".
std::string node_text(const toml::node& n) {
  if (auto v = n.as_string()) return to_toml(ParamValue{v->get()});
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_floating_point()) return to_toml(ParamValue{v->get()});
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::string o = "[";
    for (std::size_t i = 0; i < a->size(); ++i) o += (i ? ", " : "") + node_text(*a->get(i));
    return o + "]";
  }
  if (auto t = n.as_table()) {
    std::string o = "{";
    for (auto&& [k, v] : *t)
      o += (o.size() > 1 ? ", " : "") + to_toml(ParamValue{std::string(k.str())}) + " = " +
           node_text(v);
    return o + "}";
  }
  // A date, a time or a date-time, in TOML syntax (toml++ prints them to a stream).
  if (auto v = n.as_date()) return fmt::format("{}", fmt::streamed(v->get()));
  if (auto v = n.as_time()) return fmt::format("{}", fmt::streamed(v->get()));
  if (auto v = n.as_date_time()) return fmt::format("{}", fmt::streamed(v->get()));
  return "";
}

int line_of(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

// Display text of a value for labels and CSV (strings unquoted).
}  // namespace

std::string display_value(const std::string& toml_text) {
  if (toml_text.size() >= 2 && toml_text.front() == '"' && toml_text.back() == '"')
    return toml_text.substr(1, toml_text.size() - 2);
  return toml_text;
}

[[noreturn]] void sweep_error(const std::string& file, const toml::node& n, const std::string& key,
                              const std::string& expected, const std::string& found) {
  throw InputError(input_message(file, line_of(n), key, expected, found));
}

void check_sweep_memory(const SweepPlan& plan, int jobs) {
  ParamSet base = plan.scenario_params;
  for (const auto& a : plan.base)
    base.apply_override(a.key + "=" + a.text, ParamOrigin{plan.file, a.line});
  const MemoryLimit limit = memory_limit(base);
  const auto at_once =
      std::min<std::size_t>(static_cast<std::size_t>(std::max(jobs, 1)), plan.size());
  MemoryEstimate e = plan.table_memory;
  e.add(plan.run_memory, static_cast<double>(at_once),
        fmt::format("{} jobs x c{:03}'s ", at_once, plan.run_memory_config));
  if (limit.bytes <= 0 || e.total() <= limit.bytes) return;
  throw InputError(
      input_message("--jobs", 0, "", limit.expected("a sweep"),
                    fmt::format("{} jobs at once: an estimate of {}", at_once, e.text())));
}

namespace {
// A finished run's row in the table: its handle (48 bytes), its cells (about 400 bytes) and its
// line of results.csv, and its seed.
constexpr double kTableBytesPerRun = 600;

std::vector<const SweepAssign*> config_assigns(const SweepPlan& plan, int config) {
  std::size_t points = 1;
  for (const auto& [k, vals] : plan.grid) points *= vals.size();
  const auto c = static_cast<std::size_t>(config);
  std::vector<const SweepAssign*> out;
  for (const auto& a : plan.base) out.push_back(&a);
  for (const auto& a : plan.cases[c / points].sets) out.push_back(&a);
  std::vector<const SweepAssign*> chosen;
  std::size_t rem = c % points;
  for (std::size_t g = plan.grid.size(); g-- > 0;) {
    const auto& vals = plan.grid[g].second;
    chosen.insert(chosen.begin(), &vals[rem % vals.size()]);
    rem /= vals.size();
  }
  out.insert(out.end(), chosen.begin(), chosen.end());
  return out;
}

}  // namespace

SweepRun SweepPlan::run(std::size_t i) const {
  const std::size_t ns = seeds.size();
  SweepRun r;
  r.index = static_cast<int>(i);
  r.config = static_cast<int>(i / ns);
  r.seed = seeds[i % ns];
  std::size_t points = 1;
  for (const auto& [k, vals] : grid) points *= vals.size();
  const Case& c = cases[static_cast<std::size_t>(r.config) / points];
  std::string label = cases.size() > 1 ? c.label : "";
  const std::size_t fixed = base.size() + c.sets.size();  // [set] and the case come first
  const auto assigns = config_assigns(*this, r.config);
  for (std::size_t k = 0; k < assigns.size(); ++k) {
    const SweepAssign& a = *assigns[k];
    r.overrides.push_back(a.key + "=" + a.text);
    if (k < base.size()) continue;
    r.swept.emplace_back(a.key, a.text);
    if (k >= fixed)
      label += fmt::format("{}{}={}", label.empty() ? "" : " ", a.key.substr(a.key.find('.') + 1),
                           display_value(a.text));
  }
  r.label = label.empty() ? "all" : label;
  r.overrides.push_back(fmt::format("run.seed={}", r.seed));
  return r;
}

ParamSet SweepPlan::params(std::size_t i) const {
  ParamSet p = scenario_params;
  for (const SweepAssign* a : config_assigns(*this, static_cast<int>(i / seeds.size())))
    p.apply_override(a->key + "=" + a->text, ParamOrigin{file, a->line});
  p.apply_override(fmt::format("run.seed={}", seeds[i % seeds.size()]),
                   ParamOrigin{file, seeds_line});
  return p;
}

SweepPlan load_sweep(const std::string& path) {
  const std::string text = read_input_file(path, "a sweep file");
  toml::table t;
  try {
    t = toml::parse(std::string_view(text), std::string_view(path));
  } catch (const toml::parse_error& e) {
    throw InputError(
        fmt::format("{}:{}: TOML syntax error: {}", path, e.source().begin.line, e.description()));
  }
  SweepPlan plan;
  plan.file = path;
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  static const std::vector<std::string> top = {"scenario", "seeds", "set", "grid", "case"};
  for (auto&& [k, v] : t) {
    const std::string key(k.str());
    if (std::find(top.begin(), top.end(), key) == top.end())
      sweep_error(path, v, key, "one of scenario, seeds, [set], [grid], [[case]]",
                  "an unknown key");
  }
  const toml::node* sc = t.get("scenario");
  if (sc == nullptr || !sc->is_string())
    throw InputError(input_message(path, sc == nullptr ? 0 : line_of(*sc), "scenario",
                                   "a scenario file path (string)",
                                   sc == nullptr ? "nothing" : node_text(*sc)));
  const std::string sp = sc->as_string()->get();
  plan.scenario = !sp.empty() && sp[0] == '/' ? sp : dir + "/" + sp;

  plan.seeds = {1};
  std::size_t seed_count = 0;  // seeds = N: made into 1..N once the sweep's size is checked
  if (const toml::node* sn = t.get("seeds")) {
    plan.seeds.clear();
    plan.seeds_line = line_of(*sn);
    if (auto cnt = sn->as_integer()) {
      if (cnt->get() < 1)
        sweep_error(path, *sn, "seeds", "a count >= 1 or an array", node_text(*sn));
      if (static_cast<std::uint64_t>(cnt->get()) > kMaxSweepRuns)
        sweep_error(
            path, *sn, "seeds",
            fmt::format("a sweep of at most {} runs (configurations x seeds)", kMaxSweepRuns),
            fmt::format("{} seeds", cnt->get()));
      seed_count = static_cast<std::size_t>(cnt->get());
    } else if (auto arr = sn->as_array()) {
      std::set<long> seen;
      for (std::size_t i = 0; i < arr->size(); ++i) {
        auto v = arr->get(i)->as_integer();
        if (!v || v->get() < 0)
          sweep_error(path, *sn, "seeds", "non-negative integers", node_text(*arr->get(i)));
        if (!seen.insert(v->get()).second)
          sweep_error(path, *sn, "seeds", "distinct seeds (each is one run)",
                      fmt::format("{} twice", v->get()));
        plan.seeds.push_back(v->get());
      }
      if (plan.seeds.empty())
        sweep_error(path, *sn, "seeds", "at least one seed", "an empty array");
    } else {
      sweep_error(path, *sn, "seeds", "a count or an array of integers", node_text(*sn));
    }
  }

  // Assignments: [set], then cases, then the grid. run.seed belongs to `seeds`: a run.seed
  // anywhere else would be overwritten by the run's seed.
  auto assign = [&](const std::string& where, const std::string& key, const toml::node& v,
                    int line) {
    if (key == "run.seed")
      throw InputError(input_message(path, line, key,
                                     "the seeds in the sweep's `seeds` key (a count or a list)",
                                     "run.seed in " + where));
    return SweepAssign{key, node_text(v), line};
  };
  if (const toml::node* sn = t.get("set")) {
    if (!sn->is_table()) sweep_error(path, *sn, "set", "a table", node_text(*sn));
    for (auto&& [k, v] : *sn->as_table())
      plan.base.push_back(assign("[set]", std::string(k.str()), v, line_of(v)));
  }
  // Cases grouped by their `axis` (in order of first appearance): the cases of one axis are
  // alternatives, the axes are crossed with each other (and then with the grid).
  struct Axis {
    std::string name;
    std::vector<SweepPlan::Case> cases;
  };
  std::vector<Axis> axes;
  if (const toml::node* cn = t.get("case")) {
    if (!cn->is_array_of_tables())
      sweep_error(path, *cn, "case", "an array of tables ([[case]])", node_text(*cn));
    for (std::size_t i = 0; i < cn->as_array()->size(); ++i) {
      SweepPlan::Case c;
      std::string axis;
      for (auto&& [k, v] : *cn->as_array()->get(i)->as_table()) {
        if (k.str() == "label") {
          c.label = v.is_string() ? v.as_string()->get() : node_text(v);
          continue;
        }
        if (k.str() == "axis") {
          if (!v.is_string() || v.as_string()->get().empty())
            sweep_error(path, v, "case.axis", "a non-empty string naming the case's axis",
                        node_text(v));
          axis = v.as_string()->get();
          continue;
        }
        c.sets.push_back(assign("[[case]]", std::string(k.str()), v, line_of(v)));
      }
      if (c.label.empty()) c.label = fmt::format("case{}", i);
      auto ax =
          std::find_if(axes.begin(), axes.end(), [&](const Axis& a) { return a.name == axis; });
      if (ax == axes.end()) ax = axes.insert(axes.end(), Axis{axis, {}});
      ax->cases.push_back(std::move(c));
    }
  }
  // A key set by the cases of two axes would be set twice in one run, the later silently winning.
  std::map<std::string, std::size_t> axis_of;  // each key: the first axis that sets it
  for (std::size_t a = 0; a < axes.size(); ++a)
    for (const auto& c : axes[a].cases)
      for (const auto& s : c.sets) {
        const std::size_t b = axis_of.try_emplace(s.key, a).first->second;
        if (b != a)
          throw InputError(input_message(
              path, s.line, s.key,
              fmt::format("a key of one case axis only (axis \"{}\" sets it)", axes[b].name),
              fmt::format("axis \"{}\" sets it too", axes[a].name)));
      }
  // plan.cases: every combination of one case per axis (odometer order, the first axis slowest),
  // labelled by the cases of the axes that have more than one, its keys in axis order.
  std::size_t combos = 1;
  for (const auto& ax : axes) combos *= ax.cases.size();
  for (std::size_t cc = 0; !axes.empty() && cc < combos; ++cc) {
    SweepPlan::Case c;
    std::size_t rem = cc, stride = combos;
    for (const auto& ax : axes) {
      stride /= ax.cases.size();
      const SweepPlan::Case& pick = ax.cases[rem / stride];
      rem %= stride;
      if (ax.cases.size() > 1) c.label += (c.label.empty() ? "" : " ") + pick.label;
      c.sets.insert(c.sets.end(), pick.sets.begin(), pick.sets.end());
    }
    plan.cases.push_back(std::move(c));
  }
  if (plan.cases.empty()) plan.cases.push_back(SweepPlan::Case{});
  if (const toml::node* gn = t.get("grid")) {
    if (!gn->is_table()) sweep_error(path, *gn, "grid", "a table", node_text(*gn));
    for (auto&& [k, v] : *gn->as_table()) {
      const std::string key(k.str());
      if (!v.is_array() || v.as_array()->empty())
        sweep_error(path, v, "grid." + key, "a non-empty array of values", node_text(v));
      std::vector<SweepAssign> vals;
      for (std::size_t i = 0; i < v.as_array()->size(); ++i) {
        const toml::node& e = *v.as_array()->get(i);
        vals.push_back(assign("[grid]", key, e, line_of(e)));
      }
      plan.grid.emplace_back(key, std::move(vals));
    }
  }
  for (const auto& c : plan.cases)
    for (const auto& a : c.sets)
      if (std::find(plan.swept_keys.begin(), plan.swept_keys.end(), a.key) == plan.swept_keys.end())
        plan.swept_keys.push_back(a.key);
  for (const auto& [k, vals] : plan.grid)
    if (std::find(plan.swept_keys.begin(), plan.swept_keys.end(), k) == plan.swept_keys.end())
      plan.swept_keys.push_back(k);
  // The sweep's size, checked as it is multiplied out (a 65536 x 65536 grid is 2^32 runs).
  const std::size_t seeds = seed_count > 0 ? seed_count : plan.seeds.size();
  std::size_t configs = plan.cases.size();
  for (const auto& [k, vals] : plan.grid) {
    const double runs = static_cast<double>(configs) * static_cast<double>(vals.size()) *
                        static_cast<double>(seeds);
    if (configs * vals.size() * seeds > kMaxSweepRuns || runs > kMaxSweepRuns)
      throw InputError(input_message(
          path, vals.front().line, "grid." + k,
          fmt::format("a sweep of at most {} runs (configurations x seeds)", kMaxSweepRuns),
          fmt::format("{:.0f} runs ({} configurations x {} values of {} x {} seeds)", runs, configs,
                      vals.size(), k, seeds)));
    configs *= vals.size();
  }
  if (configs * seeds > kMaxSweepRuns)
    throw InputError(input_message(
        path, plan.seeds_line, "seeds",
        fmt::format("a sweep of at most {} runs (configurations x seeds)", kMaxSweepRuns),
        fmt::format("{:.0f} runs ({} configurations x {} seeds)",
                    static_cast<double>(configs) * static_cast<double>(seeds), configs, seeds)));
  plan.configs = configs;

  // Validate before any run: every assignment alone (its own line), then every configuration's
  // whole scenario (the checks across keys; the seed changes none of them).
  try {
    plan.scenario_params = read_params(plan.scenario);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: scenario: {}", input_location(path, line_of(*sc)), e.what()));
  }
  // The table of runs (held whole while the sweep runs), before it or the seeds are made, and
  // before every value is checked (a sweep too large to hold is refused at once).
  ParamSet base = plan.scenario_params;
  for (const auto& a : plan.base)
    base.apply_override(a.key + "=" + a.text, ParamOrigin{path, a.line});
  const double runs = static_cast<double>(configs) * static_cast<double>(seeds);
  plan.table_memory.parts.push_back(
      {fmt::format("the table of runs ({:.0f} runs x {:.0f} bytes)", runs, kTableBytesPerRun),
       runs * kTableBytesPerRun, "seeds"});
  const MemoryLimit limit = memory_limit(base);
  if (limit.bytes > 0 && plan.table_memory.total() > limit.bytes) {
    const bool by_seeds = plan.grid.empty() || seeds >= configs;
    throw InputError(
        input_message(path, by_seeds ? plan.seeds_line : plan.grid.back().second.front().line,
                      by_seeds ? "seeds" : "grid." + plan.grid.back().first,
                      limit.expected("a sweep"), "an estimate of " + plan.table_memory.text()));
  }
  auto check = [&](const SweepAssign& a) {
    ParamSet p = plan.scenario_params;
    p.apply_override(a.key + "=" + a.text, ParamOrigin{path, a.line});
  };
  for (const auto& a : plan.base) check(a);
  for (const auto& c : plan.cases)
    for (const auto& a : c.sets) check(a);
  for (const auto& [k, vals] : plan.grid)
    for (const auto& a : vals) check(a);
  if (seed_count > 0) {
    plan.seeds.reserve(seed_count);
    for (std::size_t s = 1; s <= seed_count; ++s) plan.seeds.push_back(static_cast<long>(s));
  }
  // Every configuration's whole scenario, and its run's memory (build_scenario checks it alone).
  for (std::size_t c = 0; c < plan.configs; ++c) {
    const Scenario s = build_scenario(plan.params(c * plan.seeds.size()));
    MemoryEstimate e = run_memory(s);
    if (c == 0 || e.total() > plan.run_memory.total()) {
      plan.run_memory = std::move(e);
      plan.run_memory_config = c;
    }
  }
  return plan;
}

}  // namespace fedrl
