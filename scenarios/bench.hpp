// `fedrl bench`: measured figures, printed; never asserted in tests.
#pragma once

#include <string>
#include <vector>

namespace fedrl {
int run_bench(const std::vector<std::string>& args);
}
