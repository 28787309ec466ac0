// A registry of components by the name a scenario uses (attacks, aggregators, strategies): a
// table of (name, factory, one-line summary), defined once per kind in its .cpp file, each
// component's factory in its own file.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace fedrl {

template <class T, class Config>
struct RegistryEntry {
  const char* name;
  std::unique_ptr<T> (*make)(const Config&);
  const char* summary;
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

}  // namespace fedrl
