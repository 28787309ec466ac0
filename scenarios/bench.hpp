// `fedrl bench`: measured figures, printed; never asserted in tests.
#pragma once

namespace fedrl {
// quick: a tenth of the work (the command line's --quick).
int run_bench(bool quick);
}  // namespace fedrl
