// The server's smoothing average (paper Eq. smooth_avg) and its alpha schedules.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "agents/policy.hpp"

namespace fedrl {

class WorkerPool;

struct SmoothingWeights {
  double alpha = 1.0;  // weight of the agent's own parameters
  double beta = 0.0;   // weight of each other agent's parameters: (1 - alpha) / (m - 1)
  int m = 1;           // number of agents in the aggregation
};

// alpha_k for round k >= 1 over m agents, with floor f = max(1/m, alpha_min). "linear":
// max(f, 1 - (1 - f) k / t), a decay from 1 (purely local) to f at round t; "constant": f.
// alpha_min = 0 is the paper's schedule (f = 1/m). m == 1 gives alpha = 1, beta = 0.
SmoothingWeights smoothing_weights(const std::string& schedule, long k, double t, int m,
                                   double alpha_min = 0.0);

// out[i] = alpha * x_i + beta * sum_{j != i} x_j for every input. Inputs are (agent id, params);
// the sum runs in increasing agent id, so the result does not depend on the input order. With a
// pool the sum is split by coordinates and the outputs by input: the same values bit for bit.
std::vector<std::pair<int, Params>> smoothing_average(
    std::vector<std::pair<int, const Params*>> inputs, const SmoothingWeights& w,
    WorkerPool* pool = nullptr);

// sum_j x_j, in the order given (each coordinate's sum of doubles in that order), split by
// coordinates over the pool's threads (null: this thread). Every x_j has `size` elements.
Params ordered_sum(const std::vector<const Params*>& xs, Eigen::Index size,
                   WorkerPool* pool = nullptr);

}  // namespace fedrl
