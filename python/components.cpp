// The Python components (components.hpp): each kind's adapter, a C++ component whose calls go to
// a Python object under the GIL.
#include "python/components.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <set>
#include <utility>
#include <vector>

#include "envs/task.hpp"
#include "federation/aggregators/aggregator.hpp"
#include "federation/attacks/attack.hpp"
#include "federation/detectors/detector.hpp"
#include "scenarios/params.hpp"

namespace fedrl::python {
namespace {

// A Python object that a run may drop without the GIL (components are destroyed with their run),
// shared by the copies of a component's factory: the reference is released under the GIL, and not
// at all once the interpreter is gone.
using PyHandle = std::shared_ptr<const py::object>;
PyHandle hold(py::object o) {
  return PyHandle(new py::object(std::move(o)), [](const py::object* p) {
    if (!Py_IsInitialized()) return;
    py::gil_scoped_acquire gil;
    delete p;
  });
}

// The agent's stream lent to Python for one call (a reset, an attack's share): expired when the
// call returns or throws, so that a Python object keeping it cannot reach a stream that is gone.
class LentRng {
 public:
  explicit LentRng(Rng& rng) : view_(std::make_shared<RngView>(&rng)) {}
  ~LentRng() { view_->expire(); }
  LentRng(const LentRng&) = delete;
  LentRng& operator=(const LentRng&) = delete;
  py::object object() const { return py::cast(view_); }

 private:
  std::shared_ptr<RngView> view_;
};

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
// Before a registry changes: refused while a run reads the registries.
void refuse_during_run(const std::string& name) {
  if (g_active_runs.load() > 0)
    throw std::runtime_error("fedrl: cannot register '" + name + "' while a run is in progress");
}
void registered(const std::string& key, const std::string& name) {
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

// What a Python rule returned, as a float64 array of `shape`; else TypeError naming the rule.
py::array_t<double, py::array::c_style | py::array::forcecast> returned_array(
    const py::handle& r, const std::vector<py::ssize_t>& shape, const std::string& what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
  bool ok = a && a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (std::size_t k = 0; ok && k < shape.size(); ++k) ok = a.shape(k) == shape[k];
  if (!ok) {
    std::string dims;
    for (py::ssize_t n : shape) dims += (dims.empty() ? "" : " x ") + std::to_string(n);
    throw py::type_error(what + " must return a " + std::to_string(shape.size()) + "-D array of " +
                         dims + " numbers, got " + py::str(py::repr(r)).cast<std::string>());
  }
  return a;
}

// Row `row` of a returned array as parameters.
Params params_of(const py::array_t<double, py::array::c_style | py::array::forcecast>& a,
                 py::ssize_t row = 0) {
  const py::ssize_t d = a.shape(a.ndim() - 1);
  return Eigen::Map<const Params>(a.data() + row * d, d);
}

// A 1-D float64 vector of `size` values from what a Python rule returned.
Params as_params(const py::handle& r, py::ssize_t size, const std::string& what) {
  return params_of(returned_array(r, {size}, what));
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
    const auto a = returned_array(r, {static_cast<py::ssize_t>(targets.size()), d},
                                  "aggregator '" + cfg_.name + "'.replies");  // a row per target
    std::vector<Reply> out;
    for (std::size_t k = 0; k < targets.size(); ++k)
      out.push_back(Reply{targets[k], params_of(a, static_cast<py::ssize_t>(k)), w, false});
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

}  // namespace

void add_aggregator(const std::string& name, py::object maker, const std::string& summary) {
  refuse_during_run(name);
  PyHandle h = hold(std::move(maker));
  fedrl::add_aggregator({name,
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

namespace {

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

}  // namespace

void add_detector(const std::string& name, py::object cls, bool reports,
                  const std::string& summary) {
  refuse_during_run(name);
  PyHandle h = hold(std::move(cls));
  fedrl::add_detector({name,
                       [h, reports](const DetectorConfig& c) -> std::unique_ptr<Detector> {
                         py::gil_scoped_acquire gil;
                         py::object inst =
                             (*h)(py::arg("n_agents") = c.n_agents, py::arg("seed") = c.seed);
                         return std::make_unique<PyDetector>(c, hold(std::move(inst)), reports);
                       },
                       summary});
  registered("defense.detector", name);
}

namespace {

// ---- tasks: environments with Gymnasium's API (_EnvAdapter in python/fedrl/__init__.py adapts
// them) ----

struct PyTaskSpec {
  std::string name;
  PyHandle factory;  // agent -> adapter (_EnvAdapter in python/fedrl/__init__.py)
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
    const LentRng lent(rng);
    observe((*adapter_).attr("reset")(seed, lent.object()));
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
      if (obs_.index < 0 || obs_.index >= num_states_)
        throw py::value_error("environment '" + spec_->name + "': observation " +
                              std::to_string(obs_.index) + " outside its Discrete(" +
                              std::to_string(num_states_) + ")");
      return;
    }
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(obs);
    if (!a)
      throw py::type_error("environment '" + spec_->name + "': an observation is not an array");
    py::ssize_t size = 1;
    for (int d : shape_) size *= d;
    if (a.size() != size)
      throw py::value_error("environment '" + spec_->name + "': an observation of " +
                            std::to_string(a.size()) + " values, its observation_space has " +
                            std::to_string(size));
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

}  // namespace

void add_task(const std::string& name, py::object factory, int max_steps,
              std::optional<double> worst_return, const std::string& summary) {
  refuse_during_run(name);
  if (max_steps < 1) throw py::value_error("max_steps must be at least 1");
  auto spec = std::make_shared<PyTaskSpec>();
  spec->name = name;
  spec->factory = hold(std::move(factory));
  spec->max_steps = max_steps;
  spec->worst_return = worst_return;
  std::shared_ptr<const PyTaskSpec> s = spec;
  fedrl::add_task({name,
                   [s](const TaskConfig& c) -> std::unique_ptr<Task> {
                     return std::make_unique<PyTask>(s, c.seed);
                   },
                   summary});
  registered("env.kind", name);
}

namespace {

// ---- attacks: an object per adversary whose share(view) -> theta^- ----
py::object array_of(const Params& x) {
  py::array_t<double> a(x.size());
  std::copy(x.data(), x.data() + x.size(), a.mutable_data());
  return a;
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
    const LentRng lent(in.rng);
    v["rng"] = lent.object();
    return as_params((*obj_).attr("share")(v), static_cast<py::ssize_t>(in.own.size()),
                     "attack '" + cfg_.name + "'.share");
  }

 private:
  PyHandle obj_;
  KnowledgeUse use_;
  bool trains_;
};

}  // namespace

void add_attack(const std::string& name, py::object maker, const std::string& knowledge,
                bool trains, const std::string& summary) {
  refuse_during_run(name);
  const KnowledgeUse use = knowledge == "omniscient" ? KnowledgeUse::kOmniscient
                           : knowledge == "either"   ? KnowledgeUse::kEither
                                                     : KnowledgeUse::kOwn;
  PyHandle h = hold(std::move(maker));
  fedrl::add_attack({name,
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

bool uses_python(const Scenario& s) {
  return is_python("env.kind", s.env_kind) ||
         is_python("defense.aggregator", s.federation.aggregator.name) ||
         is_python("defense.detector", s.federation.detector.name) ||
         std::any_of(s.adversaries.begin(), s.adversaries.end(), [](const AdversarySpec& a) {
           return is_python("adversary.attack", a.attack.name);
         });
}

ActiveRun::ActiveRun() { ++g_active_runs; }
ActiveRun::~ActiveRun() { --g_active_runs; }

}  // namespace fedrl::python
