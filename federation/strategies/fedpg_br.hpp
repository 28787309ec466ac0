// FedPG-BR's two pieces (Fan et al. 2021, Alg. 1; SPEC 12), apart from the strategy that runs
// them each round (fedpg_br.cpp), so that they can be checked by hand.
#pragma once

#include <vector>

#include "agents/learner.hpp"
#include "agents/policy.hpp"
#include "engine/rng.hpp"
#include "federation/aggregators/aggregator.hpp"

namespace fedrl {

struct FedpgBrFilter {
  double sigma = 0.06;  // the variance bound
  double delta = 0.6;   // the confidence: V = 2 ln(2K / delta)
  double alpha = 0.4;   // the Byzantine fraction tolerated
};

// The filter's G, as indices into xs (which the caller sorts by agent): radius
// T = 2 sigma sqrt(V / batch) first; if G is empty or |G| < (1 - alpha) K, radius 2 sigma.
// Empty if nobody passes at either radius.
std::vector<int> fedpg_br_filter(const AggInputs& xs, int batch, const FedpgBrFilter& f);

// log pi(traj's actions | its observations) under `policy`.
double trajectory_log_prob(const Policy& policy, const Trajectory& traj);

// The SCSG step's direction at theta_n, from the batch sampled with theta_n:
// v = (1/b) sum_j [g(tau_j | theta_n) - w_j g(tau_j | theta_0)] + mu (1/b: the estimator's
// mean, over episodes or steps), w_j = pi_theta_0(tau_j) / pi_theta_n(tau_j).
void scsg_direction(const Learner& estimator, const Policy& theta_n, const Policy& theta_0,
                    const std::vector<Trajectory>& batch, const Params& mu, Params& v);

// N_t: numpy's geometric(p), the number of trials to the first success (1, 2, ...), each trial
// a success when rng.uniform() < p.
int geometric_steps(Rng& rng, double p);

}  // namespace fedrl
