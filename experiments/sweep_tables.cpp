// The tables of a sweep: each run's row.csv, results.csv and aggregate.csv, the printed table
// (sweep_tables.hpp).
#include "experiments/sweep_tables.hpp"

#include <fmt/core.h>
#include <fmt/ostream.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <set>

#include "analysis/metrics.hpp"
#include "engine/csv.hpp"
#include "engine/files.hpp"
#include "engine/fingerprint.hpp"
#include "experiments/outputs.hpp"

namespace fedrl {

std::shared_ptr<const Header> Headers::get(const std::vector<std::string>& keys) {
  for (const auto& h : pool_)
    if (h->keys == keys) return h;
  auto h = std::make_shared<Header>();
  h->keys = keys;
  for (std::size_t i = 0; i < keys.size(); ++i) h->index.emplace(keys[i], i);
  pool_.push_back(h);
  return h;
}

// A run's folder, relative to the sweep's output folder.
std::string run_subdir(int config, long seed) {
  return fmt::format("runs/c{:03}/seed-{}", config, seed);
}

std::string run_dir(const std::string& out, int config, long seed) {
  return out + "/" + run_subdir(config, seed);
}

// A row.csv: header line and one value line.
static std::string header_line(const Metrics& m) {
  std::string h;
  for (std::size_t i = 0; i < m.size(); ++i)
    fmt::format_to(std::back_inserter(h), "{}{}", i ? "," : "", m[i].first);
  return h;
}
static std::string value_line(const Metrics& m) {
  std::string v;
  for (std::size_t i = 0; i < m.size(); ++i)
    fmt::format_to(std::back_inserter(v), "{}{}", i ? "," : "", csv_field(m[i].second));
  return v;
}

Row Headers::row(const Metrics& m) {
  std::vector<std::string> keys;
  for (const auto& [k, v] : m) keys.push_back(k);
  return Row{get(keys), value_line(m)};
}

namespace {
std::string row_digest(const std::string& header, const std::string& values) {
  Fingerprint f;
  f.add_string(header);
  f.add_string(values);
  return f.hex();
}
}  // namespace

std::string row_csv(const Metrics& m) {
  const std::string h = header_line(m), v = value_line(m);
  return h + ",row_digest\n" + v + "," + row_digest(h, v) + "\n";
}

namespace {
// The headline metrics, first in aggregate.csv in this order; the returns and trajectories to the
// target return are the control tasks' (and the gradient strategies') headline.
const std::vector<std::string>& headline_metrics() {
  static const std::vector<std::string> keys = {"win_ratio",
                                                "train_win_ratio",
                                                "baseline_win_ratio",
                                                "p_sa",
                                                "consensus_std",
                                                "consensus_norm",
                                                "policy_disagreement",
                                                "sim_time_seconds",
                                                "eval_return",
                                                "baseline_eval_return",
                                                "trajectories_to_target",
                                                "curve_trajectories_to_target"};
  return keys;
}
}  // namespace

bool aggregated_metric(const std::string& k) {
  const auto& headline = headline_metrics();
  return std::find(headline.begin(), headline.end(), k) != headline.end() ||
         k.rfind("detection_", 0) == 0 || k.rfind("mean_", 0) == 0 ||
         k.rfind("baseline_mean_", 0) == 0;
}

RunState read_row(const std::string& path, const std::string& hash, Headers& headers, Row& row,
                  std::string* why) {
  std::ifstream f(path);
  if (!f) return RunState::missing;
  auto bad = [&](int line, int column, const std::string& name, const std::string& expected,
                 const std::string& found) {
    if (why != nullptr)
      *why = fmt::format("{}:{}{}: {}{}expected {}, found {}", path, line,
                         column > 0 ? fmt::format(":{}", column) : "", name,
                         name.empty() ? "" : ": ", expected, found);
    return RunState::bad;
  };
  std::string h, v, extra;
  if (!std::getline(f, h) || !std::getline(f, v))
    return bad(1, 0, "", "a header line and a line of values", "fewer lines");
  if (std::getline(f, extra) && !extra.empty())
    return bad(3, 1, "", "a header line and a line of values", "a third line");
  const auto hs = split_csv_line(h);
  const auto vs = split_csv(v);
  if (hs.size() != vs.size() || hs.size() < 2 || hs.back() != "row_digest")
    return bad(1, 0, "", "the columns of a run's row, row_digest last",
               fmt::format("{} columns and {} values", hs.size(), vs.size()));
  // Numbers where numbers belong (aggregate.csv averages them), then the digest of the rest.
  for (std::size_t i = 0; i + 1 < hs.size(); ++i) {
    if (!aggregated_metric(hs[i])) continue;
    const std::string& t = vs[i].text;
    char* end = nullptr;
    const double d = t.empty() || t == "null" ? 0.0 : std::strtod(t.c_str(), &end);
    if (!t.empty() && t != "null" &&
        (end != t.c_str() + t.size() || !std::isfinite(d) || std::isspace(t[0])))
      return bad(2, vs[i].column, hs[i], "a number, null or nothing", shown(t));
  }
  const std::size_t cut = v.size() - vs.back().text.size() - 1;
  const std::string header = h.substr(0, h.size() - std::string(",row_digest").size());
  if (h.size() < 11 || h.compare(header.size(), std::string::npos, ",row_digest") != 0 ||
      row_digest(header, v.substr(0, cut)) != vs.back().text)
    return bad(
        2, vs.back().column, "row_digest",
        "the digest of the row's other cells (the row its run wrote)",
        shown(vs.back().text) + ", which they do not give (the row was changed after its run)");
  for (std::size_t i = 0; i + 1 < hs.size(); ++i)
    if (hs[i] == "config_hash") {
      if (vs[i].text != hash) return RunState::stale;
      row = Row{headers.get(std::vector<std::string>(hs.begin(), hs.end() - 1)), v.substr(0, cut)};
      return RunState::done;
    }
  return bad(1, 0, "config_hash", "a column config_hash", "none");
}

const char* state_name(RunState s) {
  switch (s) {
    case RunState::done:
      return "done";
    case RunState::missing:
      return "missing";
    case RunState::stale:
      return "stale";
    case RunState::bad:
      return "bad";
  }
  return "";
}

// Run i of the plan in out: finished for its current configuration (row filled), or not.
RunState run_state(const SweepPlan& plan, std::size_t i, const std::string& out, Headers& headers,
                   Row& row, std::string* why) {
  const SweepRun r = plan.run(i);
  const std::string path = run_dir(out, r.config, r.seed) + "/row.csv";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return RunState::missing;
  return read_row(path, config_hash(plan.params(i)), headers, row, why);
}

// A row's cells, looked up by column name ("" where it has no such column).
namespace {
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
}  // namespace

// The values of metric `k` over the finished seeds of configuration `config` that gave one
// (empty and null cells left out). A configuration's runs are consecutive.
static std::vector<double> metric_values(const SweepPlan& plan, const std::vector<Row>& rows,
                                         std::size_t config, const std::string& k) {
  std::vector<double> out;
  const std::size_t ns = plan.seeds.size();
  for (std::size_t i = config * ns; i < (config + 1) * ns; ++i) {
    if (!rows[i].done()) continue;
    const Cells cells(rows[i]);
    const std::string& v = cells[k];
    if (!v.empty() && v != "null")
      out.push_back(std::strtod(v.c_str(), nullptr));  // read_row checked it
  }
  return out;
}

// "mean,std,n,ci95" of a metric's values (mean and std empty without a value, ci95 if n < 2).
static std::string stats_cells(const std::vector<double>& v) {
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
  // and Student-t 95% half-width over the seeds that gave a value (the headline metrics first).
  const std::vector<std::string>& agg_keys = headline_metrics();
  std::vector<std::string> present;
  for (const auto& k : agg_keys)
    if (std::find(metric_keys.begin(), metric_keys.end(), k) != metric_keys.end())
      present.push_back(k);
  for (const auto& k : metric_keys)
    if (std::find(agg_keys.begin(), agg_keys.end(), k) == agg_keys.end() && aggregated_metric(k))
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
  for (std::size_t c = 0; c < plan.configs; ++c) {
    const SweepRun first = plan.run(c * ns);  // label and swept values of the configuration
    std::string swept;
    for (const auto& k : plan.swept_keys) {
      std::string v;
      for (const auto& [sk, sv] : first.swept)
        if (sk == k) v = display_value(sv);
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
        if (!v.empty() && v != "null") values[m].push_back(std::strtod(v.c_str(), nullptr));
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
  for (std::size_t c = 0; c < plan.configs; ++c) {
    labels.push_back(plan.run(c * seeds).label);
    width = std::max(width, labels.back().size());
  }
  fmt::print("  {:<{}} {:>6} {:>18} {:>18} {:>3}\n", "configuration", width, "seeds", "win ratio",
             "p_sa", "n");
  bool any_psa = false, partial = false;
  for (std::size_t c = 0; c < plan.configs; ++c) {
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

}  // namespace fedrl
