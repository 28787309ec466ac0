// `fedrl worker` (worker.cpp).
#pragma once

namespace fedrl {

// Serves one request from standard input (experiments/worker_client.hpp); the exit code is
// fedrl's (0, 1, or 2 for bad input, with the message on standard error).
int worker_main();

}  // namespace fedrl
