#include "agents/episode.hpp"

#include "engine/check.hpp"
#include "engine/rng.hpp"

namespace fedrl {

namespace {
// run_episode for a continuous action space: actions drawn by the policy (its mean if greedy).
EpisodeOutcome run_continuous(Environment& env, const Policy& policy, Rng& rng, bool greedy,
                              int max_steps, Trajectory* record) {
  EpisodeOutcome out;
  const int dim = env.action_dim();
  FEDRL_CHECK(dim > 0 && dim <= kMaxActionDim && policy.action_dim() == dim);
  std::array<double, kMaxActionDim> a{};
  for (int t = 0; t < max_steps; ++t) {
    const Observation& obs = env.observation();
    policy.sample_continuous(obs, rng, greedy, a.data());
    if (record != nullptr) record->push_back(Transition{obs, -1, 0.0, a});
    const StepResult r = env.step_continuous(a.data(), rng);
    if (record != nullptr) record->back().reward = r.reward;
    out.total_reward += r.reward;
    ++out.steps;
    if (r.done) {
      out.win = r.win;
      break;
    }
  }
  out.progress = env.progress();
  return out;
}
}  // namespace

EpisodeOutcome batch_outcome(const std::vector<EpisodeOutcome>& episodes) {
  EpisodeOutcome out;
  out.trajectories = static_cast<int>(episodes.size());
  if (episodes.empty()) return out;
  int wins = 0;
  for (const EpisodeOutcome& e : episodes) {
    out.total_reward += e.total_reward;
    out.steps += e.steps;
    out.progress += e.progress;
    wins += e.win ? 1 : 0;
  }
  const double b = static_cast<double>(episodes.size());
  out.total_reward /= b;
  out.progress /= b;
  out.win = 2 * wins > out.trajectories;  // most of them
  return out;
}

EpisodeOutcome run_episode(Environment& env, const Policy& policy, Rng& rng, bool greedy,
                           int max_steps, Trajectory* record, std::vector<double>* probs) {
  EpisodeOutcome out;
  env.reset(rng);
  if (env.num_actions() == 0) return run_continuous(env, policy, rng, greedy, max_steps, record);
  Eigen::VectorXd p;
  for (int t = 0; t < max_steps; ++t) {
    const Observation& obs = env.observation();
    policy.probabilities(obs, p);
    if (probs != nullptr) probs->insert(probs->end(), p.data(), p.data() + p.size());
    int a = 0;
    if (greedy) {
      for (int i = 1; i < p.size(); ++i)
        if (p[i] > p[a]) a = i;
    } else {
      a = static_cast<int>(rng.categorical(p.data(), static_cast<std::size_t>(p.size())));
    }
    if (record != nullptr) record->push_back(Transition{obs, a, 0.0});
    const StepResult r = env.step(a, rng);
    if (record != nullptr) record->back().reward = r.reward;
    out.total_reward += r.reward;
    ++out.steps;
    if (r.done) {
      out.win = r.win;
      break;
    }
  }
  out.progress = env.progress();
  return out;
}

}  // namespace fedrl
