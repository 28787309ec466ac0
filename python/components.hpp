// The adapters that make Python objects fedrl components (python/README.md): aggregators,
// detectors, attacks and tasks written in Python, added to their kind's registry under a name a
// scenario then uses. Every call into Python takes the GIL, on the thread that calls it (the event
// loop's: a run with a Python component runs its episodes on that thread alone).
#pragma once

#include <pybind11/pybind11.h>

#include <cstdint>
#include <optional>
#include <string>

#include "engine/rng.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl::python {

namespace py = pybind11;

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

// Register a Python component (a built-in name is refused; a Python one replaced) and rebuild
// the scenario table so that the name is an accepted value. Refused during a run.
void add_aggregator(const std::string& name, py::object maker, const std::string& summary);
void add_detector(const std::string& name, py::object cls, bool reports,
                  const std::string& summary);
void add_attack(const std::string& name, py::object maker, const std::string& knowledge,
                bool trains, const std::string& summary);
void add_task(const std::string& name, py::object factory, int max_steps,
              std::optional<double> worst_return, const std::string& summary);

// Whether a scenario uses a component registered from Python (its episodes then run on one thread).
bool uses_python(const Scenario& s);

// A run or sweep in progress (no component may be registered meanwhile: the registries are read
// without a lock).
struct ActiveRun {
  ActiveRun();
  ~ActiveRun();
};

}  // namespace fedrl::python
