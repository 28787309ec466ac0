// A small streaming JSON writer (objects, arrays, strings, numbers; non-finite numbers are
// written as null). Doubles use the shortest form that reads back to the same value.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace fedrl {

class JsonWriter {
 public:
  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(const std::string& k);
  JsonWriter& value(const std::string& s);
  JsonWriter& value(const char* s) { return value(std::string(s)); }
  JsonWriter& value(double d);
  JsonWriter& value(std::int64_t i);
  JsonWriter& value(std::uint64_t u);
  JsonWriter& value(int i) { return value(static_cast<std::int64_t>(i)); }
  JsonWriter& value(bool b);
  JsonWriter& null();
  // Inserts already-serialised JSON as a value.
  JsonWriter& raw(const std::string& json);
  const std::string& str() const { return out_; }

 private:
  void separate();
  void indent();
  std::string out_;
  std::vector<bool> first_;  // per open container: no element written yet
  bool after_key_ = false;
};

std::string json_escape(const std::string& s);
// Shortest round-trip decimal for a finite double ("null" otherwise).
std::string json_number(double d);

}  // namespace fedrl
