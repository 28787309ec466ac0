#include "agents/episode.hpp"

#include "engine/rng.hpp"

namespace fedrl {

EpisodeOutcome run_episode(Environment& env, const Policy& policy, Rng& rng, bool greedy,
                           int max_steps, Trajectory* record, std::vector<double>* probs) {
  EpisodeOutcome out;
  env.reset(rng);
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
