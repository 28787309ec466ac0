// `fedrl bench`: measured figures, printed; never asserted in tests.
#pragma once

#include <string>
#include <vector>

namespace fedrl {
// quick: a tenth of the work (the command line's --quick).
int run_bench(bool quick);
// `fedrl bench-case NETWORK N EPISODES`: one of bench's runs at scale, in a process of its own.
int run_bench_case(const std::vector<std::string>& args);
}  // namespace fedrl
