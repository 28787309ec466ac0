// Helpers shared by the unit tests.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "agents/policy.hpp"
#include "engine/input_error.hpp"
#include "engine/params.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace fedrl::test {

// A fresh directory for one test, removed at its end.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/fedrl-test-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  // Writes `text` to the file `name` in it; its path.
  std::string file(const std::string& name, const std::string& text) const {
    const std::string p = (path / name).string();
    std::ofstream(p) << text;
    return p;
  }
};

// A scenario from TOML text plus overrides (as `fedrl run --set` would apply them).
inline Scenario scenario_from(const std::string& toml, const std::vector<std::string>& sets = {}) {
  ParamSet p = params_from_string(toml, "test.toml");
  for (const auto& s : sets) p.apply_override(s);
  return build_scenario(p);
}

// The message of the InputError that f() throws, or "" if it throws none.
template <class F>
std::string input_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The InputError message of loading `toml` with `sets`, or "" if it loads.
inline std::string load_error(const std::string& toml, const std::vector<std::string>& sets = {}) {
  return input_error_of([&] { scenario_from(toml, sets); });
}

// The vector (a, b).
inline Params v2(double a, double b) {
  Params p(2);
  p << a, b;
  return p;
}

// A step of a tabular episode: in `state`, took `action`, got `reward`.
inline Transition step(int state, int action, double reward) {
  Transition t{Observation{}, action, reward};
  t.obs.index = state;
  return t;
}

}  // namespace fedrl::test
