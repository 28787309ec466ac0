// A registry of components by the name a scenario uses (strategies, aggregators, attacks,
// detectors, tasks): a table of (name, factory, one-line summary, declared keys), defined once per
// kind in its .cpp file, each component's factory and keys in its own file. A component declares
// the scenario keys it reads (OpenSpiel's parameter specification): adding a key to one touches
// that component's file alone; the scenario layer gathers every registry's keys into the
// reference (scenarios/params.hpp).
#pragma once

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/params.hpp"

namespace fedrl {

template <class T, class Config>
struct RegistryEntry {
  std::string name;
  std::function<std::unique_ptr<T>(const Config&)> make;
  std::string summary;
  ParamSpecs (*params)() = nullptr;  // the keys the component declares (null: none)
};

// A kind's table: the compiled-in entries, then those added at run time (outside C++: the Python
// module's rules and tasks). add() refuses a compiled-in name (std::invalid_argument) and replaces
// one added before. Not while a run reads the table: the caller (python/) refuses to add during a
// run.
template <class T, class Config>
class Registry {
 public:
  using Entry = RegistryEntry<T, Config>;
  Registry(std::initializer_list<Entry> builtin) : entries_(builtin), builtin_(entries_.size()) {}
  const std::vector<Entry>& entries() const { return entries_; }
  void add(Entry e) {
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      if (entries_[i].name != e.name) continue;
      if (i < builtin_) throw std::invalid_argument("'" + e.name + "' is a built-in component");
      entries_[i] = std::move(e);
      return;
    }
    entries_.push_back(std::move(e));
  }

 private:
  std::vector<Entry> entries_;
  std::size_t builtin_;
};

// The component registered as `name` in `table`, configured with `cfg`; null if unknown.
template <class T, class Config>
std::unique_ptr<T> make_registered(const std::vector<RegistryEntry<T, Config>>& table,
                                   const std::string& name, const Config& cfg) {
  for (const auto& e : table)
    if (name == e.name) return e.make(cfg);
  return nullptr;
}

// The names of `table`, in its order.
template <class T, class Config>
std::vector<std::string> registered_names(const std::vector<RegistryEntry<T, Config>>& table) {
  std::vector<std::string> out;
  for (const auto& e : table) out.push_back(e.name);
  return out;
}

// Every key the components of `table` declare, in its order (a key two components share comes
// twice, declared alike: ParamTable keeps one).
template <class T, class Config>
ParamSpecs registered_params(const std::vector<RegistryEntry<T, Config>>& table) {
  ParamSpecs out;
  for (const auto& e : table)
    if (e.params != nullptr)
      for (ParamSpec& s : e.params()) out.push_back(std::move(s));
  return out;
}

// A ParamSet of `specs`' defaults (a component's configuration where no scenario gives one: the
// registry's own keys, e.g. in tests).
inline ParamSet defaults_of(ParamSpecs specs) {
  return ParamSet(std::make_shared<const ParamTable>(std::move(specs)));
}

}  // namespace fedrl
