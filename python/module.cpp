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
#include "python/components.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace py = pybind11;

namespace fedrl {
namespace {

using python::ActiveRun;
using python::RngView;
using python::uses_python;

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

// jobs= of run and sweep, as the CLI's --jobs: 1 to 256, by default the number of cores.
int jobs_of(std::optional<int> jobs) {
  if (jobs && (*jobs < 1 || *jobs > 256))
    throw InputError("jobs: expected a number in [1, 256], found " + std::to_string(*jobs));
  return jobs.value_or(hardware_threads());
}

PyRunResult run(PyScenario& sc, std::optional<std::uint64_t> seed, std::optional<std::string> out,
                std::optional<int> jobs, const py::object& progress) {
  ParamSet p = sc.current();
  if (seed) p.apply_override("run.seed=" + std::to_string(*seed), ParamOrigin{"seed", 0});
  Scenario s = build_scenario(p);
  const int threads = jobs_of(jobs);  // checked even where a Python component makes it 1
  s.threads = uses_python(s) ? 1 : threads;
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
  opt.jobs = jobs_of(jobs);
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
  m.def("add_aggregator", &python::add_aggregator);
  m.def("add_detector", &python::add_detector);
  m.def("add_task", &python::add_task);
  m.def("add_attack", &python::add_attack);
}
