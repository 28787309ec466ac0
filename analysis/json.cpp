#include "analysis/json.hpp"

#include <map>

namespace fedrl {

namespace {
Json param_json(const ParamValue& v) {
  return std::visit([](const auto& x) { return Json(x); }, v);
}
}  // namespace

// The resolved parameters nested by section, sections and keys in sorted order.
Json config_object(const ParamSet& p) {
  std::map<std::string, std::map<std::string, ParamValue>> sections;
  for (const auto& [k, v] : p.values()) {
    const auto dot = k.find('.');
    sections[k.substr(0, dot)][k.substr(dot + 1)] = v;
  }
  Json out = Json::object();
  for (const auto& [sec, keys] : sections) {
    Json& o = out[sec] = Json::object();
    for (const auto& [k, v] : keys) o[k] = param_json(v);
  }
  return out;
}

std::string config_json(const ParamSet& p) { return json_text(config_object(p)); }

std::string json_text(const Json& j) {
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace fedrl
