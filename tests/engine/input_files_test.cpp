// What the engine reads for every layer: CSV lines (quotes and doubled quotes, as RFC 4180 has
// them) and typed parameter values at the bounds of their declared range.
#include <doctest/doctest.h>

#include <memory>

#include "engine/csv.hpp"
#include "engine/input_error.hpp"
#include "engine/params.hpp"

using namespace fedrl;

TEST_CASE("csv: quoted fields, doubled quotes, and a quote that closes before a comma") {
  CHECK(split_csv_line("a,b") == std::vector<std::string>{"a", "b"});
  CHECK(split_csv_line("\"x\",y") == std::vector<std::string>{"x", "y"});
  CHECK(split_csv_line("\"say \"\"hi\"\"\",2") == std::vector<std::string>{"say \"hi\"", "2"});
  CHECK(split_csv_line("\"a,b\",\"\"") == std::vector<std::string>{"a,b", ""});
  // The columns (from 1) of each field, as messages give them.
  const auto f = split_csv("ab,\"c\",d");
  REQUIRE(f.size() == 3);
  CHECK(f[1].column == 4);
  CHECK(f[2].column == 8);
  // What csv_field writes reads back.
  for (const std::string s : {"plain", "with,comma", "with \"quote\"", "\"", ""})
    CHECK(split_csv_line(csv_field(s) + "," + csv_field(s)) == std::vector<std::string>{s, s});
}

TEST_CASE("params: an exclusive minimum refuses its bound and takes what is above it") {
  auto table = std::make_shared<const ParamTable>(ParamSpecs{
      make_spec("x.rate", ParamType::kDouble, 1.0, "", "a rate", 0.0, std::nullopt, {}, true),
      make_spec("x.share", ParamType::kDouble, 0.5, "", "a share", 0.0, 1.0)});
  ParamSet p(table);
  p.apply_override("x.rate=1e-300");
  CHECK(p.get_double("x.rate") == 1e-300);
  std::string e;
  try {
    p.apply_override("x.rate=0.0");
  } catch (const InputError& err) {
    e = err.what();
  }
  CHECK(e == "--set: x.rate: expected a finite number > 0, found 0.0 (a number)");
  // An inclusive range takes both of its ends.
  p.apply_override("x.share=0");
  p.apply_override("x.share=1");
  CHECK(p.get_double("x.share") == 1.0);
}
