// fedrl._fedrl: the engine seen from Python (python/fedrl/__init__.py is the module users import).
// Scenarios are the CLI's ParamSets, runs and sweeps the CLI's, with the GIL released while the
// engine runs; rules and tasks written in Python are added to the registries under their names.
// Every call into Python made by a run happens on the thread that runs the event loop, in event
// order (a run that uses a Python component runs its episodes on that thread alone).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "engine/files.hpp"
#include "engine/fingerprint.hpp"
#include "engine/input_error.hpp"
#include "engine/process.hpp"
#include "engine/rng.hpp"
#include "engine/workers.hpp"
#include "envs/task.hpp"
#include "experiments/outputs.hpp"
#include "experiments/runner.hpp"
#include "experiments/sweep.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "federation/attacks/attack.hpp"
#include "federation/detectors/detector.hpp"
#include "federation/strategies/strategy.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace py = pybind11;

namespace fedrl {
namespace {

// A Python object that a run may drop without the GIL (components are destroyed with their run):
// the reference is released under the GIL, and not at all once the interpreter is gone.
class PyRef {
 public:
  explicit PyRef(py::object o) : o_(new py::object(std::move(o))) {}
  ~PyRef() {
    if (o_ == nullptr || !Py_IsInitialized()) return;
    py::gil_scoped_acquire gil;
    delete o_;
  }
  PyRef(const PyRef&) = delete;
  PyRef& operator=(const PyRef&) = delete;
  const py::object& operator*() const { return *o_; }

 private:
  py::object* o_;
};
// A shared reference to one (copies of a component's factory share it).
struct PyHandle {
  std::shared_ptr<PyRef> ref;
  const py::object& operator*() const { return **ref; }
};
PyHandle hold(py::object o) { return PyHandle{std::make_shared<PyRef>(std::move(o))}; }

// Runs in progress (no component may be registered meanwhile: the registries are read unlocked).
std::atomic<int> g_active_runs{0};
// The names registered from Python, per scenario key.
std::set<std::pair<std::string, std::string>>& python_names() {
  static std::set<std::pair<std::string, std::string>> names;
  return names;
}
bool is_python(const std::string& key, const std::string& name) {
  return python_names().count({key, name}) > 0;
}
void registered(const std::string& key, const std::string& name) {
  if (g_active_runs.load() > 0)
    throw std::runtime_error("fedrl: cannot register '" + name + "' while a run is in progress");
  python_names().insert({key, name});
  refresh_scenario_table();
}

// The inputs of a round as (c x d) float64 parameters and the agents' ids.
std::pair<py::array_t<double>, py::array_t<std::int64_t>> as_arrays(const AggInputs& xs) {
  const py::ssize_t c = static_cast<py::ssize_t>(xs.size());
  const py::ssize_t d = xs.empty() ? 0 : static_cast<py::ssize_t>(xs.front().theta->size());
  py::array_t<double> thetas({c, d});
  py::array_t<std::int64_t> agents(c);
  auto t = thetas.mutable_unchecked<2>();
  auto a = agents.mutable_unchecked<1>();
  for (py::ssize_t j = 0; j < c; ++j) {
    a(j) = xs[static_cast<std::size_t>(j)].agent;
    const Params& x = *xs[static_cast<std::size_t>(j)].theta;
    for (py::ssize_t i = 0; i < d; ++i) t(j, i) = x[i];
  }
  return {std::move(thetas), std::move(agents)};
}

py::array_t<std::int64_t> int_array(const std::vector<int>& v) {
  py::array_t<std::int64_t> out(static_cast<py::ssize_t>(v.size()));
  auto a = out.mutable_unchecked<1>();
  for (std::size_t k = 0; k < v.size(); ++k) a(static_cast<py::ssize_t>(k)) = v[k];
  return out;
}

// A 1-D float64 vector of `size` values from what a Python rule returned; else TypeError naming it.
Params as_params(const py::handle& r, py::ssize_t size, const std::string& what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
  } catch (const py::error_already_set&) {
  }
  if (!a || a.ndim() != 1 || a.shape(0) != size)
    throw py::type_error(what + " must return a 1-D array of " + std::to_string(size) +
                         " numbers, got " + py::str(py::repr(r)).cast<std::string>());
  Params out(size);
  auto v = a.unchecked<1>();
  for (py::ssize_t i = 0; i < size; ++i) out[i] = v(i);
  return out;
}

// ---- aggregators: an object per run with aggregate(thetas, agents, f) -> R, and optionally the
// round's replies(thetas, agents, alpha, beta, targets) -> (targets x d) and the async
// reply(thetas, agents, alpha, beta, target) -> theta^+ (the C++ rules' three levels) ----
class PyAggregator : public Aggregator {
 public:
  PyAggregator(AggregatorConfig cfg, PyHandle obj)
      : Aggregator(std::move(cfg)), obj_(std::move(obj)) {
    py::gil_scoped_acquire gil;
    const py::object& o = *obj_;
    min_ = py::hasattr(o, "min_inputs") ? o.attr("min_inputs").cast<int>() : 1;
    has_replies_ = py::hasattr(o, "replies");
    has_reply_ = py::hasattr(o, "reply");
  }
  int min_inputs() const override { return min_; }
  Params aggregate(const AggInputs& xs) const override {
    py::gil_scoped_acquire gil;
    auto [thetas, agents] = as_arrays(xs);
    const py::ssize_t d = thetas.shape(1);
    py::object r = (*obj_).attr("aggregate")(thetas, agents, cfg_.f);
    return as_params(r, d, "aggregator '" + cfg_.name + "'.aggregate");
  }
  std::vector<Reply> replies(AggInputs inputs, const SmoothingWeights& w,
                             const std::vector<int>& targets) const override {
    if (!has_replies_) return Aggregator::replies(std::move(inputs), w, targets);
    inputs = sorted_by_agent(std::move(inputs));
    py::gil_scoped_acquire gil;
    auto [thetas, agents] = as_arrays(inputs);
    const py::ssize_t d = thetas.shape(1);
    py::object r = (*obj_).attr("replies")(thetas, agents, w.alpha, w.beta, int_array(targets));
    const std::string what = "aggregator '" + cfg_.name + "'.replies";
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
    if (!a || a.ndim() != 2 || a.shape(0) != static_cast<py::ssize_t>(targets.size()) ||
        a.shape(1) != d)
      throw py::type_error(what + " must return an array of " + std::to_string(targets.size()) +
                           " x " + std::to_string(d) + " numbers (a row per target)");
    std::vector<Reply> out;
    for (std::size_t k = 0; k < targets.size(); ++k)
      out.push_back(Reply{targets[k], as_params(a[py::int_(k)], d, what), w, false});
    return out;
  }
  Reply reply(AggInputs inputs, const SmoothingWeights& w, int target) const override {
    if (!has_reply_) return Aggregator::reply(std::move(inputs), w, target);
    inputs = sorted_by_agent(std::move(inputs));
    py::gil_scoped_acquire gil;
    auto [thetas, agents] = as_arrays(inputs);
    const py::ssize_t d = thetas.shape(1);
    py::object r = (*obj_).attr("reply")(thetas, agents, w.alpha, w.beta, target);
    return Reply{target, as_params(r, d, "aggregator '" + cfg_.name + "'.reply"), w, false};
  }

 private:
  PyHandle obj_;
  int min_ = 1;
  bool has_replies_ = false, has_reply_ = false;
};

void add_python_aggregator(const std::string& name, py::object maker, const std::string& summary) {
  PyHandle h = hold(std::move(maker));
  add_aggregator({name,
                  [h](const AggregatorConfig& c) -> std::unique_ptr<Aggregator> {
                    py::object obj;
                    {
                      py::gil_scoped_acquire gil;
                      obj = (*h)();
                    }
                    return std::make_unique<PyAggregator>(c, hold(std::move(obj)));
                  },
                  summary});
  registered("defense.aggregator", name);
}

// ---- detectors: an instance of a class per run ----
class PyDetector : public Detector {
 public:
  PyDetector(DetectorConfig cfg, PyHandle inst, bool reports)
      : Detector(std::move(cfg)), inst_(std::move(inst)), reports_(reports) {}
  bool uses_updates() const override { return !reports_; }
  bool uses_reports() const override { return reports_; }
  std::vector<int> see_updates(const AggInputs& updates, const std::vector<int>& fresh) override {
    py::gil_scoped_acquire gil;
    auto [thetas, agents] = as_arrays(updates);
    return decided((*inst_).attr("see_updates")(thetas, agents, int_array(fresh)));
  }
  std::vector<int> see_reports(const std::vector<EvalReport>& reports) override {
    py::gil_scoped_acquire gil;
    std::vector<int> owner, evaluator;
    py::array_t<double> reward(static_cast<py::ssize_t>(reports.size()));
    auto r = reward.mutable_unchecked<1>();
    for (std::size_t k = 0; k < reports.size(); ++k) {
      owner.push_back(reports[k].owner);
      evaluator.push_back(reports[k].evaluator);
      r(static_cast<py::ssize_t>(k)) = reports[k].reward;
    }
    return decided((*inst_).attr("see_reports")(int_array(owner), int_array(evaluator), reward));
  }
  bool flagged(int agent) const override {
    py::gil_scoped_acquire gil;
    return py::bool_((*inst_).attr("flagged")(agent));
  }
  double statistic(int agent) const override {
    py::gil_scoped_acquire gil;
    return py::float_((*inst_).attr("statistic")(agent));
  }

 private:
  // The agents a call decided about, in increasing id, each one an agent of the run.
  std::vector<int> decided(const py::object& r) const {
    std::vector<int> out;
    if (!r.is_none())
      for (const py::handle& a : r) out.push_back(py::cast<int>(a));
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    for (int a : out)
      if (a < 0 || a >= cfg_.n_agents)
        throw py::value_error("detector '" + cfg_.name + "' decided about agent " +
                              std::to_string(a) + ", not an agent of the run (0 to " +
                              std::to_string(cfg_.n_agents - 1) + ")");
    return out;
  }
  PyHandle inst_;
  bool reports_;
};

void add_python_detector(const std::string& name, py::object cls, bool reports,
                         const std::string& summary) {
  PyHandle h = hold(std::move(cls));
  add_detector({name,
                [h, reports](const DetectorConfig& c) -> std::unique_ptr<Detector> {
                  py::gil_scoped_acquire gil;
                  py::object inst =
                      (*h)(py::arg("n_agents") = c.n_agents, py::arg("seed") = c.seed);
                  return std::make_unique<PyDetector>(c, hold(std::move(inst)), reports);
                },
                summary});
  registered("defense.detector", name);
}

// ---- tasks: environments with Gymnasium's API (python/fedrl/_env.py adapts them) ----
// The agent's stream during a reset, for an environment that wants fedrl's draws.
class RngView {
 public:
  explicit RngView(Rng* rng) : rng_(rng) {}
  double uniform(double lo, double hi) { return live().uniform(lo, hi); }
  std::uint64_t integers(std::uint64_t n) { return live().uniform_int(n); }
  double normal() { return live().normal(); }
  void expire() { rng_ = nullptr; }

 private:
  Rng& live() {
    if (rng_ == nullptr) throw py::value_error("fedrl's rng is valid only during reset()");
    return *rng_;
  }
  Rng* rng_;
};

struct PyTaskSpec {
  std::string name;
  PyHandle factory;  // agent -> adapter (python/fedrl/_env.py EnvAdapter)
  int max_steps = 500;
  std::optional<double> worst_return;
};

class PyEnvironment : public Environment {
 public:
  PyEnvironment(std::shared_ptr<const PyTaskSpec> spec, int agent, std::uint64_t seed, int copy = 0)
      : spec_(std::move(spec)), agent_(agent), seed_(seed), copy_(copy) {
    py::gil_scoped_acquire gil;
    adapter_ = hold((*spec_->factory)(agent));
    const py::object& a = *adapter_;
    num_actions_ = a.attr("num_actions").cast<int>();
    action_dim_ = a.attr("action_dim").cast<int>();
    low_ = a.attr("action_low").cast<std::vector<double>>();
    high_ = a.attr("action_high").cast<std::vector<double>>();
    num_states_ = a.attr("num_states").cast<int>();
    shape_ = a.attr("feature_shape").cast<std::vector<int>>();
  }
  std::string name() const override { return spec_->name; }
  int num_actions() const override { return num_actions_; }
  int action_dim() const override { return action_dim_; }
  double action_low(int d) const override { return low_.at(static_cast<std::size_t>(d)); }
  double action_high(int d) const override { return high_.at(static_cast<std::size_t>(d)); }
  int num_states() const override { return num_states_; }
  std::vector<int> feature_shape() const override { return shape_; }
  void reset(Rng& rng) override {
    py::gil_scoped_acquire gil;
    // The first reset seeds the environment (Gymnasium's convention) from a stream of its own,
    // so that the agent's stream is left for the draws the environment asks of it.
    py::object seed = py::none();
    if (!seeded_) {
      seed = py::int_(Rng::stream(seed_, static_cast<std::uint64_t>(agent_),
                                  "task:python:" + std::to_string(copy_))
                          .next_u64() >>
                      1);
      seeded_ = true;
    }
    auto view = std::make_shared<RngView>(&rng);
    py::object obs = (*adapter_).attr("reset")(seed, py::cast(view));
    view->expire();
    observe(obs);
  }
  const Observation& observation() const override { return obs_; }
  StepResult step(int action, Rng& /*rng*/) override {
    py::gil_scoped_acquire gil;
    return result((*adapter_).attr("step")(action));
  }
  StepResult step_continuous(const double* action, Rng& /*rng*/) override {
    py::gil_scoped_acquire gil;
    py::array_t<double> a(action_dim_);
    for (int d = 0; d < action_dim_; ++d) a.mutable_at(d) = action[d];
    return result((*adapter_).attr("step")(a));
  }
  void set_objective(Objective o) override { opposite_ = o == Objective::kOpposite; }
  // A fresh instance from the factory (an evaluation copy, the server's environment), seeded
  // from its own stream.
  std::unique_ptr<Environment> clone() const override {
    auto e = std::make_unique<PyEnvironment>(spec_, agent_, seed_, ++clones_);
    e->opposite_ = opposite_;
    return e;
  }

 private:
  void observe(const py::object& obs) {
    if (num_states_ > 0) {
      obs_.index = obs.cast<int>();
      return;
    }
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(obs);
    if (!a)
      throw py::type_error("environment '" + spec_->name + "': an observation is not an array");
    obs_.features.assign(a.data(), a.data() + a.size());
  }
  StepResult result(const py::object& r) {
    const py::tuple t = r.cast<py::tuple>();  // (obs, reward, terminated, truncated, win)
    observe(t[0]);
    StepResult s;
    s.reward = t[1].cast<double>();
    if (opposite_) s.reward = -s.reward;
    const bool terminated = t[2].cast<bool>();
    s.truncated = t[3].cast<bool>() && !terminated;
    s.done = terminated || s.truncated;
    s.win = t[4].cast<bool>();
    return s;
  }
  std::shared_ptr<const PyTaskSpec> spec_;
  int agent_;
  std::uint64_t seed_;
  int copy_;
  mutable int clones_ = 0;
  PyHandle adapter_;
  int num_actions_ = 0, action_dim_ = 0, num_states_ = 0;
  std::vector<double> low_, high_;
  std::vector<int> shape_;
  Observation obs_;
  bool seeded_ = false, opposite_ = false;
};

class PyTask : public Task {
 public:
  PyTask(std::shared_ptr<const PyTaskSpec> spec, std::uint64_t seed)
      : spec_(std::move(spec)), seed_(seed) {}
  std::unique_ptr<Environment> make(int agent) const override {
    return std::make_unique<PyEnvironment>(spec_, agent, seed_);
  }
  int max_steps() const override { return spec_->max_steps; }
  std::optional<double> worst_return() const override { return spec_->worst_return; }

 private:
  std::shared_ptr<const PyTaskSpec> spec_;
  std::uint64_t seed_;
};

void add_python_task(const std::string& name, py::object factory, int max_steps,
                     std::optional<double> worst_return, const std::string& summary) {
  if (max_steps < 1) throw py::value_error("max_steps must be at least 1");
  auto spec = std::make_shared<PyTaskSpec>();
  spec->name = name;
  spec->factory = hold(std::move(factory));
  spec->max_steps = max_steps;
  spec->worst_return = worst_return;
  std::shared_ptr<const PyTaskSpec> s = spec;
  add_task({name,
            [s](const TaskConfig& c) -> std::unique_ptr<Task> {
              return std::make_unique<PyTask>(s, c.seed);
            },
            summary});
  registered("env.kind", name);
}

// ---- attacks: an object per adversary whose share(view) -> theta^- ----
py::object array_of(const Params& x) {
  py::array_t<double> a(x.size());
  std::copy(x.data(), x.data() + x.size(), a.mutable_data());
  return std::move(a);
}

class PyAttack : public Attack {
 public:
  PyAttack(AttackConfig cfg, PyHandle obj, KnowledgeUse use, bool trains)
      : Attack(std::move(cfg)), obj_(std::move(obj)), use_(use), trains_(trains) {}
  KnowledgeUse knowledge_use() const override { return use_; }
  bool trains() const override { return trains_; }
  Params share(const AttackInput& in) override {
    py::gil_scoped_acquire gil;
    py::dict v;
    v["initial"] = array_of(in.initial);
    v["own"] = array_of(in.own);
    v["exchanged"] = in.exchanged;
    v["last_sent"] = in.exchanged ? array_of(in.last_sent) : py::none();
    v["last_received"] = in.exchanged ? array_of(in.last_received) : py::none();
    v["alpha"] = in.last_weights.alpha;
    v["beta"] = in.last_weights.beta;
    v["m"] = in.last_weights.m;
    // The honest mean the adversary knows: the round's (omniscient), else recovered from its
    // last exchange (recover_mean), else None.
    Params mu;
    if (in.honest != nullptr)
      v["mean"] = array_of(in.honest->mean);
    else
      v["mean"] = recover_mean(in, mu) ? array_of(mu) : py::none();
    if (in.honest != nullptr) {
      AggInputs xs;
      for (std::size_t j = 0; j < in.honest->updates.size(); ++j)
        xs.push_back(AggInput{static_cast<int>(j), in.honest->updates[j]});
      v["honest"] = as_arrays(xs).first;
    } else {
      v["honest"] = py::none();
    }
    auto rng = std::make_shared<RngView>(&in.rng);
    v["rng"] = py::cast(rng);
    py::object r;
    try {
      r = (*obj_).attr("share")(v);
    } catch (...) {
      rng->expire();
      throw;
    }
    rng->expire();
    return as_params(r, static_cast<py::ssize_t>(in.own.size()),
                     "attack '" + cfg_.name + "'.share");
  }

 private:
  PyHandle obj_;
  KnowledgeUse use_;
  bool trains_;
};

void add_python_attack(const std::string& name, py::object maker, const std::string& knowledge,
                       bool trains, const std::string& summary) {
  const KnowledgeUse use = knowledge == "omniscient" ? KnowledgeUse::kOmniscient
                           : knowledge == "either"   ? KnowledgeUse::kEither
                                                     : KnowledgeUse::kOwn;
  PyHandle h = hold(std::move(maker));
  add_attack({name,
              [h, use, trains](const AttackConfig& c) -> std::unique_ptr<Attack> {
                py::object obj;
                {
                  py::gil_scoped_acquire gil;
                  py::dict cfg;
                  cfg["lam"] = c.lambda;
                  cfg["knowledge"] = c.knowledge;
                  cfg["norm_match"] = c.norm_match;
                  cfg["n_agents"] = c.n_agents;
                  cfg["n_adversaries"] = c.n_adversaries;
                  obj = (*h)(cfg);
                }
                return std::make_unique<PyAttack>(c, hold(std::move(obj)), use, trains);
              },
              summary});
  registered("adversary.attack", name);
}

// ---- scenarios, runs, sweeps ----
// A scenario's values, kept under the newest table (a Python component registered after the
// scenario was made is an accepted value).
struct PyScenario {
  ParamSet params;
  ParamSet& current() {
    if (&params.table() != scenario_table().get()) params.rebind(scenario_table());
    return params;
  }
};

ParamSet python_override(ParamSet p, const std::string& key, const std::string& toml) {
  p.apply_override(key + "=" + toml, ParamOrigin{"python", 0});
  return p;
}

bool uses_python(const Scenario& s) {
  return is_python("env.kind", s.env_kind) ||
         is_python("defense.aggregator", s.federation.aggregator.name) ||
         is_python("defense.detector", s.federation.detector.name) ||
         std::any_of(s.adversaries.begin(), s.adversaries.end(), [](const AdversarySpec& a) {
           return is_python("adversary.attack", a.attack.name);
         });
}

struct PyRunResult {
  std::string summary_json, episodes_csv, fingerprint, params_fingerprint, out;
};

// Every 50 ms of a run at most: checks for Ctrl-C and calls the caller's progress function (the
// fraction of training episodes begun, in [0, 1]), under the GIL.
class Interrupts {
 public:
  explicit Interrupts(const py::object* progress) : progress_(progress) {}
  void operator()(double fraction) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(50)) return;
    last_ = now;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (progress_ != nullptr) (*progress_)(fraction);
  }

 private:
  const py::object* progress_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

struct ActiveRun {
  ActiveRun() { ++g_active_runs; }
  ~ActiveRun() { --g_active_runs; }
};

PyRunResult run(PyScenario& sc, std::optional<std::uint64_t> seed, std::optional<std::string> out,
                std::optional<int> jobs, const py::object& progress) {
  ParamSet p = sc.current();
  if (seed) p.apply_override("run.seed=" + std::to_string(*seed), ParamOrigin{"seed", 0});
  Scenario s = build_scenario(p);
  if (jobs && (*jobs < 1 || *jobs > 256))
    throw InputError("jobs: expected a number in [1, 256], found " + std::to_string(*jobs));
  s.threads = uses_python(s) ? 1 : jobs ? *jobs : hardware_threads();
  std::optional<OutputDir> dir;
  if (out) dir.emplace(*out, "out");
  ActiveRun active;
  RunResult r;
  {
    py::gil_scoped_release release;
    Interrupts check(progress.is_none() ? nullptr : &progress);
    r = run_scenario(s, [&check](double f) { check(f); });
    if (dir) write_outputs(dir->path(), s, r);
  }
  if (dir) dir->keep();
  return PyRunResult{summary_json(s, r), episodes_csv(s, r), r.fingerprint, r.params_fingerprint,
                     out.value_or("")};
}

std::string sweep(const std::string& path, std::optional<int> jobs, std::optional<std::string> out,
                  bool quiet) {
  SweepOptions opt;
  opt.jobs = jobs.value_or(hardware_threads());
  if (opt.jobs < 1 || opt.jobs > 256)
    throw InputError("jobs: expected a number in [1, 256], found " + std::to_string(opt.jobs));
  const SweepPlan plan = load_sweep(path);
  if (out) {
    opt.out = *out;
    opt.out_option = "out";
  } else {
    opt.out = "runs/" + file_stem(path);
    opt.out_option = "the output directory";
  }
  opt.quiet = quiet;
  ActiveRun active;
  // Ctrl-C ends the process, as it ends `fedrl sweep` (nothing in a sweep asks Python's flag):
  // every finished run is kept, and the same call resumes the sweep.
  const PyOS_sighandler_t before = PyOS_setsig(SIGINT, SIG_DFL);
  try {
    py::gil_scoped_release release;
    run_sweep(plan, opt);
  } catch (...) {
    PyOS_setsig(SIGINT, before);
    throw;
  }
  PyOS_setsig(SIGINT, before);
  return opt.out;
}

template <class Table>
py::list names_of(const Table& t) {
  py::list out;
  for (const auto& e : t) out.append(py::make_tuple(e.name, e.summary));
  return out;
}

py::dict explain() {
  py::dict keys;
  for (const ParamSpec& s : param_specs()) {
    py::dict k;
    k["type"] = type_name(s.type);
    k["default"] = to_toml(s.def);
    k["unit"] = s.unit;
    k["doc"] = s.doc;
    k["accepts"] = expected_text(s);
    k["choices"] = s.choices;
    keys[py::str(s.key)] = k;
  }
  py::dict comps;
  comps["federation.strategy"] = names_of(strategy_registry());
  comps["defense.aggregator"] = names_of(aggregator_registry());
  comps["defense.detector"] = names_of(detector_registry());
  comps["adversary.attack"] = names_of(attack_registry());
  comps["env.kind"] = names_of(task_registry());
  py::dict out;
  out["keys"] = keys;
  out["components"] = comps;
  return out;
}

}  // namespace
}  // namespace fedrl

PYBIND11_MODULE(_fedrl, m) {
  using namespace fedrl;
  m.doc() = "fedrl's engine (import fedrl, not this module)";
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  m.attr("version") = FEDRL_VERSION;
  m.attr("fingerprint_epoch") = kFingerprintEpoch;
  m.def("set_program", [](const std::string& path) { set_executable_path(path); });

  py::class_<PyScenario>(m, "ScenarioParams")
      .def_static("load", [](const std::string& path) { return PyScenario{read_params(path)}; })
      .def_static("defaults", [] { return PyScenario{default_params()}; })
      .def("set",
           [](PyScenario& s, const std::string& key, const std::string& toml) {
             s.params = python_override(s.current(), key, toml);
           })
      .def("reset", [](PyScenario& s, const std::string& key) { s.params.reset(key); })
      .def("get",
           [](const PyScenario& s, const std::string& k) { return to_toml(s.params.value(k)); })
      .def("copy", [](const PyScenario& s) { return PyScenario{s.params}; })
      .def("file", [](const PyScenario& s) { return s.params.file(); })
      .def("values",
           [](const PyScenario& s) {
             std::vector<std::pair<std::string, std::string>> out;
             for (const auto& [k, v] : s.params.values()) out.emplace_back(k, to_toml(v));
             return out;
           })
      .def("check", [](PyScenario& s) { build_scenario(s.current()); });

  py::class_<PyRunResult>(m, "RunOutput")
      .def_readonly("summary_json", &PyRunResult::summary_json)
      .def_readonly("episodes_csv", &PyRunResult::episodes_csv)
      .def_readonly("fingerprint", &PyRunResult::fingerprint)
      .def_readonly("params_fingerprint", &PyRunResult::params_fingerprint)
      .def_readonly("out", &PyRunResult::out);

  py::class_<RngView, std::shared_ptr<RngView>>(m, "Rng")
      .def("uniform", &RngView::uniform, py::arg("low"), py::arg("high"))
      .def("integers", &RngView::integers, py::arg("n"))
      .def("normal", &RngView::normal);

  m.def("run", &run, py::arg("scenario"), py::arg("seed") = py::none(), py::arg("out") = py::none(),
        py::arg("jobs") = py::none(), py::arg("progress") = py::none());
  m.def("sweep", &sweep, py::arg("path"), py::arg("jobs") = py::none(), py::arg("out") = py::none(),
        py::arg("quiet") = true);
  m.def("explain", &explain);
  m.def("add_aggregator", &add_python_aggregator);
  m.def("add_detector", &add_python_detector);
  m.def("add_task", &add_python_task);
  m.def("add_attack", &add_python_attack);
}
