#include "scenarios/sweep.hpp"

#include <fmt/core.h>
#include <toml++/toml.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <map>
#include <mutex>
#include <thread>

#include "analysis/metrics.hpp"
#include "analysis/summary.hpp"
#include "engine/fingerprint.hpp"
#include "scenarios/files.hpp"
#include "scenarios/input_error.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl {

namespace {

// TOML text of a scalar or array node (what `--set key=TEXT` accepts).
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
  return "";
}

// Display text of a value for labels and CSV (strings unquoted).
std::string display(const std::string& toml_text) {
  if (toml_text.size() >= 2 && toml_text.front() == '"' && toml_text.back() == '"')
    return toml_text.substr(1, toml_text.size() - 2);
  return toml_text;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) {
    if (c == '"') o += '"';
    o += c;
  }
  return o + "\"";
}

[[noreturn]] void sweep_error(const std::string& file, const toml::node& n, const std::string& key,
                              const std::string& expected, const std::string& found) {
  throw InputError(
      input_message(file, static_cast<int>(n.source().begin.line), key, expected, found));
}

std::string config_hash(const ParamSet& p) {
  Fingerprint f;
  f.add_string(config_json(p));
  return f.hex();
}

// Caches honest-twin results shared by the runs of a sweep (keyed by the twin's configuration).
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
    if (compute) mine.set_value(run_once(twin));
    return fut.get();
  }

 private:
  std::mutex mu_;
  std::map<std::string, std::shared_future<RunResult>> cache_;
};

}  // namespace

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
    throw InputError(input_message(path, 0, "scenario", "a scenario file path (string)",
                                   sc == nullptr ? "nothing" : "another type"));
  const std::string sp = sc->as_string()->get();
  plan.scenario = !sp.empty() && sp[0] == '/' ? sp : dir + "/" + sp;

  std::vector<long> seeds = {1};
  if (const toml::node* sn = t.get("seeds")) {
    seeds.clear();
    if (auto cnt = sn->as_integer()) {
      if (cnt->get() < 1) sweep_error(path, *sn, "seeds", "a count >= 1 or an array", "0");
      for (long s = 1; s <= cnt->get(); ++s) seeds.push_back(s);
    } else if (auto arr = sn->as_array()) {
      for (std::size_t i = 0; i < arr->size(); ++i) {
        auto v = arr->get(i)->as_integer();
        if (!v || v->get() < 0)
          sweep_error(path, *sn, "seeds", "non-negative integers", node_text(*arr->get(i)));
        seeds.push_back(v->get());
      }
      if (seeds.empty()) sweep_error(path, *sn, "seeds", "at least one seed", "an empty array");
    } else {
      sweep_error(path, *sn, "seeds", "a count or an array of integers", node_text(*sn));
    }
  }

  // Base overrides, then cases, then the grid.
  struct Assign {
    std::string key, text;
    const toml::node* node;
  };
  std::vector<Assign> base;
  if (const toml::node* sn = t.get("set")) {
    if (!sn->is_table()) sweep_error(path, *sn, "set", "a table", node_text(*sn));
    for (auto&& [k, v] : *sn->as_table()) base.push_back({std::string(k.str()), node_text(v), &v});
  }
  struct Case {
    std::string label;
    std::vector<Assign> sets;
  };
  std::vector<Case> cases;
  if (const toml::node* cn = t.get("case")) {
    if (!cn->is_array_of_tables())
      sweep_error(path, *cn, "case", "an array of tables ([[case]])", node_text(*cn));
    for (std::size_t i = 0; i < cn->as_array()->size(); ++i) {
      Case c;
      for (auto&& [k, v] : *cn->as_array()->get(i)->as_table()) {
        if (k.str() == "label") {
          c.label = v.is_string() ? v.as_string()->get() : node_text(v);
          continue;
        }
        c.sets.push_back({std::string(k.str()), node_text(v), &v});
      }
      if (c.label.empty()) c.label = fmt::format("case{}", i);
      cases.push_back(std::move(c));
    }
  }
  if (cases.empty()) cases.push_back(Case{});
  std::vector<std::pair<std::string, std::vector<Assign>>> grid;
  if (const toml::node* gn = t.get("grid")) {
    if (!gn->is_table()) sweep_error(path, *gn, "grid", "a table", node_text(*gn));
    for (auto&& [k, v] : *gn->as_table()) {
      const std::string key(k.str());
      if (!v.is_array() || v.as_array()->empty())
        sweep_error(path, v, "grid." + key, "a non-empty array of values", node_text(v));
      std::vector<Assign> vals;
      for (std::size_t i = 0; i < v.as_array()->size(); ++i)
        vals.push_back({key, node_text(*v.as_array()->get(i)), &v});
      grid.emplace_back(key, std::move(vals));
    }
  }
  for (const auto& c : cases)
    for (const auto& a : c.sets)
      if (std::find(plan.swept_keys.begin(), plan.swept_keys.end(), a.key) == plan.swept_keys.end())
        plan.swept_keys.push_back(a.key);
  for (const auto& [k, vals] : grid)
    if (std::find(plan.swept_keys.begin(), plan.swept_keys.end(), k) == plan.swept_keys.end())
      plan.swept_keys.push_back(k);

  // Validate every assignment once against the scenario (a clear error before any run).
  const ParamSet scenario_params = ParamSet::from_file(plan.scenario);
  auto check = [&](const Assign& a) {
    ParamSet p = scenario_params;
    try {
      p.apply_override(a.key + "=" + a.text);
    } catch (const InputError& e) {
      std::string msg = e.what();
      const std::string prefix = "--set: ";
      if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
      throw InputError(fmt::format("{}:{}: {}", path, a.node->source().begin.line, msg));
    }
  };
  for (const auto& a : base) check(a);
  for (const auto& c : cases)
    for (const auto& a : c.sets) check(a);
  for (const auto& [k, vals] : grid)
    for (const auto& a : vals) check(a);

  // Expand: case x grid (odometer order, last key fastest) x seeds.
  std::size_t points = 1;
  for (const auto& [k, vals] : grid) points *= vals.size();
  int index = 0, config = 0;
  for (const auto& c : cases) {
    for (std::size_t pt = 0; pt < points; ++pt) {
      std::vector<const Assign*> chosen;
      std::size_t rem = pt;
      for (std::size_t g = grid.size(); g-- > 0;) {
        chosen.insert(chosen.begin(), &grid[g].second[rem % grid[g].second.size()]);
        rem /= grid[g].second.size();
      }
      std::string label = cases.size() > 1 ? c.label : "";
      std::vector<std::pair<std::string, std::string>> swept;
      std::vector<std::string> ov;
      for (const auto& a : base) ov.push_back(a.key + "=" + a.text);
      for (const auto& a : c.sets) {
        ov.push_back(a.key + "=" + a.text);
        swept.emplace_back(a.key, a.text);
      }
      for (const Assign* a : chosen) {
        ov.push_back(a->key + "=" + a->text);
        swept.emplace_back(a->key, a->text);
        label += (label.empty() ? "" : " ") + a->key.substr(a->key.find('.') + 1) + "=" +
                 display(a->text);
      }
      if (label.empty()) label = "all";
      for (long seed : seeds) {
        SweepRun r;
        r.index = index++;
        r.config = config;
        r.label = label;
        r.swept = swept;
        r.overrides = ov;
        r.overrides.push_back(fmt::format("run.seed={}", seed));
        r.seed = seed;
        plan.runs.push_back(std::move(r));
      }
      ++config;
    }
  }
  plan.configs = config;
  return plan;
}

namespace {

struct Row {
  bool done = false;
  std::vector<std::pair<std::string, std::string>> metrics;
};

std::string run_dir(const std::string& out, const SweepRun& r) {
  return fmt::format("{}/runs/c{:03}/seed-{}", out, r.config, r.seed);
}

// A row.csv: header line and one value line.
std::string row_csv(const std::vector<std::pair<std::string, std::string>>& m) {
  std::string h, v;
  for (std::size_t i = 0; i < m.size(); ++i) {
    const char* sep = i ? "," : "";
    fmt::format_to(std::back_inserter(h), "{}{}", sep, m[i].first);
    fmt::format_to(std::back_inserter(v), "{}{}", sep, csv_field(m[i].second));
  }
  return h + "\n" + v + "\n";
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool q = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (q) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        q = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      q = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

bool read_row(const std::string& path, const std::string& hash,
              std::vector<std::pair<std::string, std::string>>& m) {
  std::ifstream f(path);
  if (!f) return false;
  std::string h, v;
  if (!std::getline(f, h) || !std::getline(f, v)) return false;
  const auto hs = split_csv_line(h), vs = split_csv_line(v);
  if (hs.size() != vs.size()) return false;
  m.clear();
  for (std::size_t i = 0; i < hs.size(); ++i) m.emplace_back(hs[i], vs[i]);
  for (const auto& [k, val] : m)
    if (k == "config_hash") return val == hash;
  return false;
}

std::string metric(const std::vector<std::pair<std::string, std::string>>& m,
                   const std::string& k) {
  for (const auto& [key, v] : m)
    if (key == k) return v;
  return "";
}

// The values of metric `k` over the finished seeds of configuration `config` that gave one
// (empty and null cells left out).
std::vector<double> metric_values(const SweepPlan& plan, const std::vector<Row>& rows, int config,
                                  const std::string& k) {
  std::vector<double> out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (plan.runs[i].config != config || !rows[i].done) continue;
    const std::string v = metric(rows[i].metrics, k);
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
  // results.csv
  std::vector<std::string> metric_keys;
  for (const auto& r : rows)
    if (r.done) {
      for (const auto& [k, v] : r.metrics) metric_keys.push_back(k);
      break;
    }
  std::string res = "run,config,label";
  for (const auto& k : plan.swept_keys) cell(res, csv_field(k));
  res += ",seed";
  for (const auto& k : metric_keys) cell(res, k);
  res += "\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].done) continue;
    const SweepRun& r = plan.runs[i];
    res += fmt::format("{},{},{}", r.index, r.config, csv_field(r.label));
    for (const auto& k : plan.swept_keys) {
      std::string v;
      for (const auto& [sk, sv] : r.swept)
        if (sk == k) v = display(sv);
      cell(res, csv_field(v));
    }
    res += fmt::format(",{}", r.seed);
    for (const auto& k : metric_keys) cell(res, csv_field(metric(rows[i].metrics, k)));
    res += "\n";
  }
  write_file_atomic(out + "/results.csv", res);

  // aggregate.csv: per configuration the seeds run and, per metric, the mean, sample std, count
  // and Student-t 95% half-width over the seeds that gave a value.
  static const std::vector<std::string> agg_keys = {
      "win_ratio",     "train_win_ratio", "baseline_win_ratio", "p_sa",
      "consensus_std", "consensus_norm",  "sim_time_seconds"};
  std::vector<std::string> present;
  for (const auto& k : agg_keys)
    if (std::find(metric_keys.begin(), metric_keys.end(), k) != metric_keys.end())
      present.push_back(k);
  for (const auto& k : metric_keys)
    if (std::find(agg_keys.begin(), agg_keys.end(), k) == agg_keys.end() &&
        (k.rfind("detection_", 0) == 0 || k.rfind("mean_", 0) == 0 ||
         k.rfind("baseline_mean_", 0) == 0))
      present.push_back(k);
  std::string agg = "config,label";
  for (const auto& k : plan.swept_keys) cell(agg, csv_field(k));
  agg += ",seeds";
  for (const auto& k : present)
    fmt::format_to(std::back_inserter(agg), ",{0}_mean,{0}_std,{0}_n,{0}_ci95", k);
  agg += "\n";
  for (int c = 0; c < plan.configs; ++c) {
    const SweepRun* first = nullptr;
    int n = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (plan.runs[i].config != c || !rows[i].done) continue;
      if (first == nullptr) first = &plan.runs[i];
      ++n;
    }
    if (first == nullptr) continue;
    agg += fmt::format("{},{}", c, csv_field(first->label));
    for (const auto& k : plan.swept_keys) {
      std::string v;
      for (const auto& [sk, sv] : first->swept)
        if (sk == k) v = display(sv);
      cell(agg, csv_field(v));
    }
    agg += fmt::format(",{}", n);
    for (const auto& k : present) cell(agg, stats_cells(metric_values(plan, rows, c, k)));
    agg += "\n";
  }
  write_file_atomic(out + "/aggregate.csv", agg);
}

}  // namespace

int run_sweep(const SweepPlan& plan, const SweepOptions& opt) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (ec) throw std::runtime_error(opt.out + ": cannot create the output directory");
  const std::size_t n = plan.runs.size();
  std::vector<Row> rows(n);
  std::vector<Scenario> scenarios;
  scenarios.reserve(n);
  for (const auto& r : plan.runs) scenarios.push_back(load_scenario(plan.scenario, r.overrides));
  // Reuse finished runs with an unchanged configuration.
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < n; ++i) {
    const std::string hash = config_hash(scenarios[i].params);
    if (read_row(run_dir(opt.out, plan.runs[i]) + "/row.csv", hash, rows[i].metrics))
      rows[i].done = true;
    else
      todo.push_back(i);
  }
  if (!opt.quiet)
    fmt::print(stderr, "fedrl sweep: {} runs ({} configurations), {} to run, {} reused, {} jobs\n",
               n, plan.configs, todo.size(), n - todo.size(), opt.jobs);
  std::mutex mu;
  write_tables(plan, rows, opt.out);
  TwinCache twins;
  std::atomic<std::size_t> next{0};
  std::size_t finished = 0;
  const auto t0 = std::chrono::steady_clock::now();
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
        const Scenario& s = scenarios[i];
        const RunResult r =
            run_scenario(s, {}, [&](const Scenario& twin) { return twins.get(twin); });
        auto m = metric_columns(r);
        m.emplace_back("config_hash", config_hash(s.params));
        const std::string dir = run_dir(opt.out, plan.runs[i]);
        write_outputs(dir, s, r);
        write_file_atomic(dir + "/row.csv", row_csv(m));
        std::lock_guard<std::mutex> lock(mu);
        rows[i].metrics = std::move(m);
        rows[i].done = true;
        ++finished;
        write_tables(plan, rows, opt.out);
        if (!opt.quiet) {
          const double el =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          const double left = el / finished * (todo.size() - finished);
          fmt::print(
              stderr,
              "fedrl sweep: [{}/{}] {} seed {} done; {:.0f} s elapsed, about {:.0f} s left\n",
              finished, todo.size(), plan.runs[i].label, plan.runs[i].seed, el, left);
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
  if (failure) std::rethrow_exception(failure);

  if (!opt.quiet) {
    // A short table: per configuration, mean +- std of the headline metrics over the seeds, and
    // n, the seeds that gave a p_sa (none where the honest twin wins nothing).
    fmt::print("fedrl sweep {}: {} runs, results in {}/results.csv and aggregate.csv\n", plan.file,
               n, opt.out);
    fmt::print("  {:<48} {:>6} {:>18} {:>18} {:>3}\n", "configuration", "seeds", "win ratio",
               "p_sa", "n");
    bool any_psa = false, partial = false;
    for (int c = 0; c < plan.configs; ++c) {
      std::string label;
      std::size_t seeds = 0;
      for (const auto& r : plan.runs)
        if (r.config == c) {
          label = r.label;
          ++seeds;
        }
      const SampleStats wr = sample_stats(metric_values(plan, rows, c, "win_ratio"));
      const SampleStats ps = sample_stats(metric_values(plan, rows, c, "p_sa"));
      std::string psa = "-";
      if (ps.n == 1) psa = fmt::format("{:6.2f}%", 100 * ps.mean);
      if (ps.n > 1) psa = fmt::format("{:6.2f}% +- {:5.2f}", 100 * ps.mean, 100 * ps.std);
      any_psa = any_psa || ps.n > 0;
      partial = partial || ps.n < seeds;
      fmt::print("  {:<48} {:6} {:8.4f} +- {:6.4f} {:>18} {:3}\n", label, seeds, wr.mean, wr.std,
                 psa, ps.n);
    }
    if (any_psa && partial)
      fmt::print("  n: the seeds with a p_sa (it is undefined where the honest twin scores 0)\n");
  }
  return static_cast<int>(todo.size());
}

}  // namespace fedrl
