// fedrl-fingerprints: runs one scenario and prints its two fingerprints (the ordered event trace
// with the final parameters, and the final parameters alone), "FINGERPRINT PARAMS_FINGERPRINT".
// It needs only the library layers (no command-line library, no SimGrid module), so that it
// builds with any compiler and standard library: tools/compilers.sh compares its output across
// g++ / libstdc++ and clang++ / libc++ at -O2 and -O3.
// Usage: fedrl-fingerprints SCENARIO [KEY=VALUE]...   (exit 2: bad input; 3: needs SimGrid)
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "engine/input_error.hpp"
#include "experiments/runner.hpp"
#include "scenarios/scenario.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::fputs(
        "usage: fedrl-fingerprints SCENARIO [KEY=VALUE]...\n"
        "Runs the scenario (with the overrides, as fedrl run --set) and prints\n"
        "\"FINGERPRINT PARAMS_FINGERPRINT\". Exit 2 on bad input, 3 if the scenario needs the\n"
        "simgrid network (not built into this program).\n",
        argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  try {
    const std::vector<std::string> sets(argv + 2, argv + argc);
    const fedrl::Scenario s = fedrl::load_scenario(argv[1], sets);
    if (s.network.model == "simgrid") {
      std::fprintf(stderr, "fedrl-fingerprints: %s needs the simgrid network\n", argv[1]);
      return 3;
    }
    const fedrl::RunResult r = fedrl::run_once(s);
    std::printf("%s %s\n", r.fingerprint.c_str(), r.params_fingerprint.c_str());
    return 0;
  } catch (const fedrl::InputError& e) {
    std::fprintf(stderr, "fedrl-fingerprints: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fedrl-fingerprints: %s\n", e.what());
    return 1;
  }
}
