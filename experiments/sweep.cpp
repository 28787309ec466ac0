#include "experiments/sweep.hpp"

#include <fmt/core.h>
#include <fmt/ostream.h>
#include <toml++/toml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "analysis/metrics.hpp"
#include "experiments/outputs.hpp"
#include "engine/csv.hpp"
#include "engine/fingerprint.hpp"
#include "engine/files.hpp"
#include "engine/input_error.hpp"
#include "experiments/runner.hpp"
#include "scenarios/scenario.hpp"
#include "experiments/worker_client.hpp"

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
std::string display(const std::string& toml_text) {
  if (toml_text.size() >= 2 && toml_text.front() == '"' && toml_text.back() == '"')
    return toml_text.substr(1, toml_text.size() - 2);
  return toml_text;
}


[[noreturn]] void sweep_error(const std::string& file, const toml::node& n, const std::string& key,
                              const std::string& expected, const std::string& found) {
  throw InputError(input_message(file, line_of(n), key, expected, found));
}

// Caches honest-twin results shared by the runs of a sweep (keyed by the twin's configuration).
// It keeps what apply_baseline and the wall time need, not the twin's per-episode records.
class TwinCache {
 public:
  RunResult get(const Scenario& twin) {
    const std::string key = config_hash(twin.params);
    std::shared_future<RunResult> fut;
    std::promise<RunResult> mine;
    bool compute = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      auto it = cache_.find(key);
      if (it == cache_.end()) {
        fut = mine.get_future().share();
        cache_.emplace(key, fut);
        compute = true;
      } else {
        fut = it->second;
      }
    }
    if (compute) {
      try {
        RunResult full = run_once(twin);
        RunResult slim;
        slim.win_ratio = full.win_ratio;
        slim.mean_safe_flight = full.mean_safe_flight;
        slim.wall_seconds = full.wall_seconds;
        mine.set_value(std::move(slim));
      } catch (...) {
        mine.set_exception(std::current_exception());
      }
    }
    return fut.get();
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::shared_future<RunResult>> cache_;
};

// The assignments of configuration `config`: [set], its case's, then its grid values.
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
                           display(a.text));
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
  if (const toml::node* sn = t.get("seeds")) {
    plan.seeds.clear();
    plan.seeds_line = line_of(*sn);
    if (auto cnt = sn->as_integer()) {
      if (cnt->get() < 1)
        sweep_error(path, *sn, "seeds", "a count >= 1 or an array", node_text(*sn));
      for (long s = 1; s <= cnt->get(); ++s) plan.seeds.push_back(s);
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
  std::size_t points = 1;
  for (const auto& [k, vals] : plan.grid) points *= vals.size();
  plan.configs = static_cast<int>(plan.cases.size() * points);

  // Validate before any run: every assignment alone (its own line), then every configuration's
  // whole scenario (the checks across keys; the seed changes none of them).
  try {
    plan.scenario_params = read_params(plan.scenario);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: scenario: {}", input_location(path, line_of(*sc)), e.what()));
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
  for (int c = 0; c < plan.configs; ++c)
    build_scenario(plan.params(static_cast<std::size_t>(c) * plan.seeds.size()));
  return plan;
}

namespace {

using Metrics = std::vector<std::pair<std::string, std::string>>;

// The column names of row.csv files, shared by every row that has them.
struct Header {
  std::vector<std::string> keys;
  std::map<std::string, std::size_t> index;
};

// A finished run's results.csv cells, kept as its CSV value line (a few hundred bytes a run).
struct Row {
  std::shared_ptr<const Header> header;  // null: not finished
  std::string cells;
  bool done() const { return header != nullptr; }
};

// A run's folder, relative to the sweep's output folder.
std::string run_subdir(int config, long seed) {
  return fmt::format("runs/c{:03}/seed-{}", config, seed);
}

std::string run_dir(const std::string& out, int config, long seed) {
  return out + "/" + run_subdir(config, seed);
}

// A row.csv: header line and one value line.
std::string header_line(const Metrics& m) {
  std::string h;
  for (std::size_t i = 0; i < m.size(); ++i)
    fmt::format_to(std::back_inserter(h), "{}{}", i ? "," : "", m[i].first);
  return h;
}
std::string value_line(const Metrics& m) {
  std::string v;
  for (std::size_t i = 0; i < m.size(); ++i)
    fmt::format_to(std::back_inserter(v), "{}{}", i ? "," : "", csv_field(m[i].second));
  return v;
}
std::string row_csv(const Metrics& m) { return header_line(m) + "\n" + value_line(m) + "\n"; }


// One Header per distinct column list (rows of one sweep nearly always share one).
class Headers {
 public:
  std::shared_ptr<const Header> get(const std::vector<std::string>& keys) {
    for (const auto& h : pool_)
      if (h->keys == keys) return h;
    auto h = std::make_shared<Header>();
    h->keys = keys;
    for (std::size_t i = 0; i < keys.size(); ++i) h->index.emplace(keys[i], i);
    pool_.push_back(h);
    return h;
  }
  Row row(const Metrics& m) {
    std::vector<std::string> keys;
    for (const auto& [k, v] : m) keys.push_back(k);
    return Row{get(keys), value_line(m)};
  }

 private:
  std::vector<std::shared_ptr<const Header>> pool_;
};

// The row of a finished run from its row.csv, if it holds `hash` (the run's configuration).
bool read_row(const std::string& path, const std::string& hash, Headers& headers, Row& row) {
  std::ifstream f(path);
  if (!f) return false;
  std::string h, v;
  if (!std::getline(f, h) || !std::getline(f, v)) return false;
  const auto hs = split_csv_line(h), vs = split_csv_line(v);
  if (hs.size() != vs.size()) return false;
  for (std::size_t i = 0; i < hs.size(); ++i)
    if (hs[i] == "config_hash") {
      if (vs[i] != hash) return false;
      row = Row{headers.get(hs), v};
      return true;
    }
  return false;
}

enum class RunState { done, missing, stale };

const char* state_name(RunState s) {
  switch (s) {
    case RunState::done:
      return "done";
    case RunState::missing:
      return "missing";
    case RunState::stale:
      return "stale";
  }
  return "";
}

// Run i of the plan in out: finished for its current configuration (row filled), or not.
RunState run_state(const SweepPlan& plan, std::size_t i, const std::string& out, Headers& headers,
                   Row& row) {
  const SweepRun r = plan.run(i);
  const std::string path = run_dir(out, r.config, r.seed) + "/row.csv";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return RunState::missing;
  if (read_row(path, config_hash(plan.params(i)), headers, row)) return RunState::done;
  return RunState::stale;
}

// A row's cells, looked up by column name ("" where it has no such column).
class Cells {
 public:
  explicit Cells(const Row& r) : header_(*r.header), values_(split_csv_line(r.cells)) {}
  const std::string& operator[](const std::string& k) const {
    static const std::string none;
    auto it = header_.index.find(k);
    return it == header_.index.end() || it->second >= values_.size() ? none : values_[it->second];
  }

 private:
  const Header& header_;
  std::vector<std::string> values_;
};

// The values of metric `k` over the finished seeds of configuration `config` that gave one
// (empty and null cells left out). A configuration's runs are consecutive.
std::vector<double> metric_values(const SweepPlan& plan, const std::vector<Row>& rows, int config,
                                  const std::string& k) {
  std::vector<double> out;
  const std::size_t ns = plan.seeds.size();
  for (std::size_t i = config * ns; i < (config + 1) * ns; ++i) {
    if (!rows[i].done()) continue;
    const Cells cells(rows[i]);
    const std::string& v = cells[k];
    if (!v.empty() && v != "null") out.push_back(std::stod(v));
  }
  return out;
}

// "mean,std,n,ci95" of a metric's values (mean and std empty without a value, ci95 if n < 2).
std::string stats_cells(const std::vector<double>& v) {
  const SampleStats st = sample_stats(v);
  if (st.n == 0) return ",,0,";
  return fmt::format("{},{},{},{}", csv_number(st.mean), csv_number(st.std), st.n,
                     st.ci95 ? csv_number(*st.ci95) : "");
}

void write_tables(const SweepPlan& plan, const std::vector<Row>& rows, const std::string& out) {
  auto cell = [](std::string& row, const std::string& text) {  // ",text"
    row += ',';
    row += text;
  };
  std::vector<std::string> metric_keys;
  for (const auto& r : rows)
    if (r.done()) {
      metric_keys = r.header->keys;
      break;
    }
  // aggregate.csv: per configuration the seeds run and, per metric, the mean, sample std, count
  // and Student-t 95% half-width over the seeds that gave a value.
  static const std::vector<std::string> agg_keys = {
      "win_ratio",     "train_win_ratio", "baseline_win_ratio",  "p_sa",
      "consensus_std", "consensus_norm",  "policy_disagreement", "sim_time_seconds"};
  std::vector<std::string> present;
  for (const auto& k : agg_keys)
    if (std::find(metric_keys.begin(), metric_keys.end(), k) != metric_keys.end())
      present.push_back(k);
  for (const auto& k : metric_keys)
    if (std::find(agg_keys.begin(), agg_keys.end(), k) == agg_keys.end() &&
        (k.rfind("detection_", 0) == 0 || k.rfind("mean_", 0) == 0 ||
         k.rfind("baseline_mean_", 0) == 0))
      present.push_back(k);

  std::string res = "run,config,label";
  for (const auto& k : plan.swept_keys) cell(res, csv_field(k));
  res += ",seed";
  for (const auto& k : metric_keys) cell(res, k);
  res += "\n";
  std::string agg = "config,label";
  for (const auto& k : plan.swept_keys) cell(agg, csv_field(k));
  agg += ",seeds";
  for (const auto& k : present)
    fmt::format_to(std::back_inserter(agg), ",{0}_mean,{0}_std,{0}_n,{0}_ci95", k);
  agg += "\n";
  const std::size_t ns = plan.seeds.size();
  for (int c = 0; c < plan.configs; ++c) {
    const SweepRun first = plan.run(c * ns);  // label and swept values of the configuration
    std::string swept;
    for (const auto& k : plan.swept_keys) {
      std::string v;
      for (const auto& [sk, sv] : first.swept)
        if (sk == k) v = display(sv);
      cell(swept, csv_field(v));
    }
    int n = 0;
    std::vector<std::vector<double>> values(present.size());
    for (std::size_t i = c * ns; i < (c + 1) * ns; ++i) {
      if (!rows[i].done()) continue;
      ++n;
      const Cells cells(rows[i]);
      res += fmt::format("{},{},{}{},{}", i, c, csv_field(first.label), swept, plan.seeds[i % ns]);
      for (const auto& k : metric_keys) cell(res, csv_field(cells[k]));
      res += "\n";
      for (std::size_t m = 0; m < present.size(); ++m) {
        const std::string& v = cells[present[m]];
        if (!v.empty() && v != "null") values[m].push_back(std::stod(v));
      }
    }
    if (n == 0) continue;
    agg += fmt::format("{},{}{},{}", c, csv_field(first.label), swept, n);
    for (const auto& v : values) cell(agg, stats_cells(v));
    agg += "\n";
  }
  write_file_atomic(out + "/results.csv", res);
  write_file_atomic(out + "/aggregate.csv", agg);
}

// A finished run's outputs and row.csv (its results.csv row) in dir; returns the row.
Metrics write_run(const std::string& dir, const Scenario& s, const RunResult& r) {
  auto m = metric_columns(r);
  m.emplace_back("config_hash", config_hash(s.params));
  write_outputs(dir, s, r);
  write_file_atomic(dir + "/row.csv", row_csv(m));
  return m;
}

// The per-configuration table on stdout: mean +- std of the headline metrics over the seeds, and
// n, the seeds that gave a p_sa (none where the honest twin wins nothing).
void print_table(const SweepPlan& plan, const std::vector<Row>& rows, const std::string& out) {
  fmt::print("fedrl sweep {}: {} runs, results in {}/results.csv and aggregate.csv\n", plan.file,
             plan.size(), out);
  const std::size_t seeds = plan.seeds.size();
  std::vector<std::string> labels;
  std::size_t width = 48;  // the label column: at least 48, as wide as the longest label
  for (int c = 0; c < plan.configs; ++c) {
    labels.push_back(plan.run(c * seeds).label);
    width = std::max(width, labels.back().size());
  }
  fmt::print("  {:<{}} {:>6} {:>18} {:>18} {:>3}\n", "configuration", width, "seeds", "win ratio",
             "p_sa", "n");
  bool any_psa = false, partial = false;
  for (int c = 0; c < plan.configs; ++c) {
    const std::string& label = labels[static_cast<std::size_t>(c)];
    const SampleStats wr = sample_stats(metric_values(plan, rows, c, "win_ratio"));
    const SampleStats ps = sample_stats(metric_values(plan, rows, c, "p_sa"));
    std::string psa = "-";
    if (ps.n == 1) psa = fmt::format("{:6.2f}%", 100 * ps.mean);
    if (ps.n > 1) psa = fmt::format("{:6.2f}% +- {:5.2f}", 100 * ps.mean, 100 * ps.std);
    any_psa = any_psa || ps.n > 0;
    partial = partial || ps.n < seeds;
    fmt::print("  {:<{}} {:6} {:8.4f} +- {:6.4f} {:>18} {:3}\n", label, width, seeds, wr.mean,
               wr.std, psa, ps.n);
  }
  if (any_psa && partial)
    fmt::print("  n: the seeds with a p_sa (it is undefined where the honest twin scores 0)\n");
}

}  // namespace

bool in_selection(std::size_t index, const SweepOptions& opt) {
  return opt.shards <= 0 ||
         static_cast<int>(index % static_cast<std::size_t>(opt.shards)) == opt.shard;
}

void sweep_run_to_dir(const std::string& scenario, const std::vector<std::string>& overrides,
                      const std::string& dir) {
  const Scenario s = load_scenario(scenario, overrides);
  write_run(dir, s, run_scenario(s));
}

int run_sweep(const SweepPlan& plan, const SweepOptions& opt) {
  using Clock = std::chrono::steady_clock;
  // Created (and found writable) only now that the whole sweep is valid; removed again if the
  // sweep fails before writing anything into it.
  const OutputDir out_dir(opt.out, opt.out_option);
  const std::string& out = out_dir.path();
  const std::size_t n = plan.size();
  std::vector<Row> rows(n);
  Headers headers;
  // Reuse finished runs with an unchanged configuration (hashed only where a row.csv exists).
  const bool sharded = opt.shards > 0;
  std::vector<std::size_t> todo;
  std::size_t selected = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!in_selection(i, opt)) continue;
    ++selected;
    const std::string row =
        run_dir(out, static_cast<int>(i / plan.seeds.size()), plan.seeds[i % plan.seeds.size()]) +
        "/row.csv";
    if (!std::filesystem::exists(row) ||
        !read_row(row, config_hash(plan.params(i)), headers, rows[i]))
      todo.push_back(i);
  }
  if (!opt.quiet && sharded)
    fmt::print(stderr, "fedrl sweep: shard {}/{}: {} of {} runs, {} to run, {} reused, {} jobs\n",
               opt.shard, opt.shards, selected, n, todo.size(), selected - todo.size(), opt.jobs);
  else if (!opt.quiet)
    fmt::print(stderr, "fedrl sweep: {} runs ({} configurations), {} to run, {} reused, {} jobs\n",
               n, plan.configs, todo.size(), n - todo.size(), opt.jobs);
  std::mutex mu;
  if (!sharded && todo.size() < n) write_tables(plan, rows, out);
  // The tables are rewritten as runs finish, at most about once a second (and never taking more
  // than a tenth of the time), and at the end.
  auto last_write = Clock::now();
  double write_cost = 0.0;
  TwinCache twins;
  std::atomic<std::size_t> next{0};
  std::size_t finished = 0;
  const auto t0 = Clock::now();
  std::exception_ptr failure;
  auto worker = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (failure) return;
      }
      const std::size_t i = todo[k];
      try {
        const SweepRun run = plan.run(i);
        const Scenario s = build_scenario(plan.params(i));
        const std::string dir = run_dir(out, run.config, run.seed);
        Metrics m;
        Row worker_row;
        if (needs_own_process(s)) {
          run_sweep_run_in_worker(plan.scenario, run.overrides, dir);
          std::lock_guard<std::mutex> lock(mu);  // headers is shared
          if (!read_row(dir + "/row.csv", config_hash(s.params), headers, worker_row))
            throw std::runtime_error(dir + "/row.csv: the worker process left no row for this run");
        } else {
          const RunResult r =
              run_scenario(s, {}, [&](const Scenario& twin) { return twins.get(twin); });
          m = write_run(dir, s, r);
        }
        std::lock_guard<std::mutex> lock(mu);
        rows[i] = worker_row.done() ? worker_row : headers.row(m);
        ++finished;
        const auto now = Clock::now();
        if (!sharded && std::chrono::duration<double>(now - last_write).count() >=
                            std::max(1.0, 10 * write_cost)) {
          write_tables(plan, rows, out);
          last_write = Clock::now();
          write_cost = std::chrono::duration<double>(last_write - now).count();
        }
        if (!opt.quiet) {
          const double el = std::chrono::duration<double>(Clock::now() - t0).count();
          const double left = el / finished * (todo.size() - finished);
          fmt::print(
              stderr,
              "fedrl sweep: [{}/{}] {} seed {} done; {:.0f} s elapsed, about {:.0f} s left\n",
              finished, todo.size(), run.label, run.seed, el, left);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!failure) failure = std::current_exception();
        return;
      }
    }
  };
  std::vector<std::thread> threads;
  const int jobs = std::max(1, std::min<int>(opt.jobs, static_cast<int>(todo.size())));
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  // Every finished run, even on a failure (a shard writes no table).
  if (!sharded && finished > 0) write_tables(plan, rows, out);
  if (failure) std::rethrow_exception(failure);

  if (opt.quiet) return static_cast<int>(todo.size());
  if (sharded)
    fmt::print(
        "fedrl sweep {}: shard {}/{}: {} of {} runs in {}/runs ({} run now, {} reused); "
        "once every shard is done, --merge writes the tables\n",
        plan.file, opt.shard, opt.shards, selected, n, out, todo.size(), selected - todo.size());
  else
    print_table(plan, rows, out);
  return static_cast<int>(todo.size());
}

int merge_sweep(const SweepPlan& plan, const SweepOptions& opt) {
  const std::size_t n = plan.size();
  std::vector<Row> rows(n);
  Headers headers;
  std::vector<std::string> missing;
  std::size_t not_done = 0;
  constexpr std::size_t kShown = 20;
  for (std::size_t i = 0; i < n; ++i) {
    const RunState st = run_state(plan, i, opt.out, headers, rows[i]);
    if (st == RunState::done) continue;
    if (++not_done > kShown) continue;
    const SweepRun r = plan.run(i);
    missing.push_back(fmt::format(
        "  run {} (c{:03} seed {}, {}): {}", r.index, r.config, r.seed, r.label,
        st == RunState::missing ? "no row.csv"
                                : "its row.csv is of another configuration or unreadable"));
  }
  if (not_done > 0) {
    fmt::print(stderr, "fedrl sweep: {}: {} of {} runs are not finished, no table written:\n",
               opt.out, not_done, n);
    for (const auto& line : missing) fmt::print(stderr, "{}\n", line);
    if (not_done > kShown) fmt::print(stderr, "  and {} more\n", not_done - kShown);
    fmt::print(stderr,
               "Run them (the shard I/N that holds run R has I = R mod N, or the whole sweep "
               "without --shard), then merge again; --list shows each run's state.\n");
    return kSweepIncomplete;
  }
  write_tables(plan, rows, opt.out);
  if (!opt.quiet) print_table(plan, rows, opt.out);
  return 0;
}

std::string sweep_list_tsv(const SweepPlan& plan, const SweepOptions& opt) {
  // A label is one TSV field: no tab or line break in it.
  auto field = [](std::string v) {
    std::replace_if(
        v.begin(), v.end(), [](char c) { return c == '\t' || c == '\n' || c == '\r'; }, ' ');
    return v;
  };
  std::string o = "run\tconfig\tseed\tstate\tdir\tlabel\n";
  Headers headers;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    if (!in_selection(i, opt)) continue;
    Row row;
    const RunState st = run_state(plan, i, opt.out, headers, row);
    const SweepRun r = plan.run(i);
    fmt::format_to(std::back_inserter(o), "{}\t{}\t{}\t{}\t{}\t{}\n", r.index, r.config, r.seed,
                   state_name(st), run_subdir(r.config, r.seed), field(r.label));
  }
  return o;
}

}  // namespace fedrl
