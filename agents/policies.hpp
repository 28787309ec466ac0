// The policy an agent learns with, chosen by what its environment offers, and each policy
// kind's scenario keys:
//  - a discrete state space (Environment::num_states() > 0): the tabular softmax, every parameter
//    federation.init_value;
//  - image observations (feature_shape() = {channels, height, width}): the CNN (CnnPolicy), shaped
//    by the autonav.conv_*, autonav.hidden, autonav.init_seed and autonav.output_gain keys;
//  - a feature vector (feature_shape() = {d}): the MLP (MlpPolicy, the policy.* keys), with a
//    categorical head for discrete actions and a Gaussian head for continuous ones.
// Every agent's policy starts from the same parameters (SPEC 2).
#pragma once

#include <memory>

#include "agents/cnn_policy.hpp"
#include "agents/mlp_policy.hpp"
#include "agents/policy.hpp"
#include "engine/params.hpp"
#include "envs/environment.hpp"

namespace fedrl {

// The keys of every policy kind.
ParamSpecs policy_params();
// The policy for `env` (its initial parameters), from the scenario's values; throws InputError for
// a network that does not fit the observations.
std::unique_ptr<Policy> make_policy(const ParamSet& p, const Environment& env);
// The CNN for observations of `shape` ({channels, height, width}) and `actions` actions.
CnnConfig cnn_config(const ParamSet& p, const std::vector<int>& shape, int actions);
// The MLP for `env`'s feature vectors and actions.
MlpConfig mlp_config(const ParamSet& p, const Environment& env);

}  // namespace fedrl
