// JSON through nlohmann::json (Debian's nlohmann-json3-dev). Not Boost.JSON: it needs Boost
// 1.75 or later, and Debian 12's libboost-json1.81-dev conflicts with the Boost 1.74 that
// libsimgrid-dev depends on.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "engine/params.hpp"

namespace fedrl {

// Objects keep their keys in insertion order: the order of summary.json is part of its format.
using Json = nlohmann::ordered_json;

// The text fedrl writes: two-space indentation and a final newline. Finite numbers read back
// to the same double; non-finite ones are null. Invalid UTF-8 in a string becomes U+FFFD.
std::string json_text(const Json& j);

// The resolved parameters nested by section, sections and keys in sorted order; and its text.
Json config_object(const ParamSet& p);
std::string config_json(const ParamSet& p);

}  // namespace fedrl
