// The server's rounds under a gradient strategy (fedpg, fedpg_br; Strategy::gradients): a closed
// round's gradients move the server's one policy (Strategy::step), every agent of the round gets
// the new theta (and the next round's batch size) once the server's own work is done; under async
// rounds each gradient is applied as it arrives, at its staleness; a late gradient (deadline) or
// one a round did not expect is not used, and its agent gets the current theta (federation.hpp).
#include "engine/check.hpp"
#include "federation/federation_impl.hpp"

namespace fedrl {

void Federation::note_staleness(int i) {
  const auto s = static_cast<std::uint64_t>(server_->version - agents_[i]->version);
  counters_.staleness_sum += s;
  ++counters_.staleness_count;
  counters_.staleness_max = std::max(counters_.staleness_max, s);
}

void Federation::gradient_round(long k, Round& r, const AggInputs& inputs) {
  for (const AggInput& x : inputs) note_staleness(x.agent);
  const ServerStep st = strategy_->step(*server_, inputs, k);
  if (st.stepped) ++counters_.server_steps;
  if (st.filtered)  // the strategy judged every gradient it was given: its flags
    for (const AggInput& x : inputs) {
      const bool out =
          std::find(st.excluded.begin(), st.excluded.end(), x.agent) != st.excluded.end();
      response_.record(sim_.now(), k, x.agent, out);
    }
  server_->batch = strategy_->next_batch(*server_, cfg_.learner.batch);
  r.weights = SmoothingWeights{1.0, 0.0, 1};
  r.server_trajectories = st.server_trajectories;
  round_log_.push_back(RoundRecord{k, static_cast<int>(inputs.size()), 1.0, r.opened, sim_.now(),
                                   false, st.server_trajectories});
  sim_.trace().record(sim_.now(), k_round_, -1, k, static_cast<std::int64_t>(inputs.size()));
  if (server_hook_) server_hook_(k, *server_->policy);
  // Every agent the round holds (an excluded one too) gets theta when the server is done.
  after(st.compute_time, [this, k] {
    Round& rd = rounds_.at(k);
    for (const auto& [id, p] : rd.got)
      rd.pending[id] = Reply{id, server_->policy->params(), rd.weights, false};
    finish_round(k);
  });
}

void Federation::gradient_answer(int i, long k, const Body& p, bool step) {
  if (!step || response_.excluded(i)) {
    reply(i, k, server_->policy->params(), SmoothingWeights{1.0, 0.0, 1});
    return;
  }
  note_staleness(i);
  const ServerStep st = strategy_->step(*server_, AggInputs{AggInput{i, &p->theta}}, k);
  if (st.stepped) ++counters_.server_steps;
  if (st.filtered)
    response_.record(sim_.now(), k, i,
                     std::find(st.excluded.begin(), st.excluded.end(), i) != st.excluded.end());
  server_->batch = strategy_->next_batch(*server_, cfg_.learner.batch);
  sim_.trace().record(sim_.now(), k_round_, i, k, 1);
  round_log_.push_back(RoundRecord{k, 1, 1.0, sim_.now(), sim_.now() + st.compute_time, false,
                                   st.server_trajectories});
  // The server's k-th "round" under async rounds: its k K-th gradient (K = the agents), whoever
  // sent it (a straggler's own count would lag the others').
  ++async_gradients_;
  if (server_hook_ && async_gradients_ % static_cast<std::uint64_t>(num_agents()) == 0)
    server_hook_(static_cast<long>(async_gradients_ / static_cast<std::uint64_t>(num_agents())),
                 *server_->policy);
  after(st.compute_time, [this, i, k] {
    reply(i, k, server_->policy->params(), SmoothingWeights{1.0, 0.0, 1});
  });
}

}  // namespace fedrl
