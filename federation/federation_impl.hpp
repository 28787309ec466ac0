// The federation's state, shared by its files (client.cpp, server.cpp, protocol.cpp,
// federation.cpp); not for use outside federation/.
#pragma once

#include <map>
#include <memory>
#include <vector>

#include "agents/episode.hpp"
#include "federation/federation.hpp"
#include "federation/protocol.hpp"
#include "network/network_model.hpp"

namespace fedrl {

// An agent, as the client sees it (and the adversary's view of its last exchange).
struct Federation::Agent {
  int id = 0;
  std::unique_ptr<Environment> env;
  std::unique_ptr<Policy> policy;
  std::unique_ptr<Attack> attack;
  int attack_start = 1;
  bool fake_eval = true;
  double fake_eval_reward = -1.0;
  bool estimate_own = false;
  Time step_time = 0, update_time = 0;
  Time attack_sent = -1;  // its first attacking update (-1: none yet)
  long attack_round = 0;
  Learner learner;
  Rng rng_train, rng_attack, rng_eval;
  int episode = 0;  // episodes begun
  bool done = false;
  int comm = 1;         // the interval the agent knows
  long comm_round = 0;  // the round of the reply it learnt it from
  bool waiting = false;
  long wait_round = 0;
  long sent_round = 0;  // the round of its latest update (0: none)
  EventId timeout;
  // The adversary's view of its last exchange.
  bool exchanged = false;
  Params last_sent, last_received;
  SmoothingWeights last_weights;
  EpisodeOutcome outcome;  // of the episode begun last (deferred work writes it)
  Params update;           // its parameters for the update message, if has_update
  bool has_update = false;
  Ticket end_ticket;       // the place of its end event
  int begin_comm = 1;      // the interval it knew when it began
  std::size_t record = 0;  // its EpisodeRecord
  // Gradient strategies: the batch size of its next round, its gradient estimate of the round, and
  // the server's steps behind the theta it holds.
  int batch = 1;
  Params gradient;
  long version = 0;
  std::vector<Eigen::Index> tensors;  // its policy's tensor_starts()
  explicit Agent(LearnerConfig lc) : learner(std::move(lc)) {}
};

// A round at the server.
struct Federation::Round {
  long k = 0;
  std::vector<int> expected;
  std::map<int, Body> got;
  Time opened = 0;
  bool closing = false;  // aggregation scheduled
  bool closed = false;   // aggregated; later updates are late
  bool cross_eval = false;
  bool deadline_started = false;  // deadline rounds: its clock runs (an admissible update came)
  EventId deadline_event;
  SmoothingWeights weights;
  std::map<int, Reply> pending;       // replies held back during cross-evaluation
  std::map<int, EvalReport> results;  // cross-evaluation: policy owner -> its report
  std::size_t eval_expected = 0;      // reports asked for
  bool evaluated = false;             // the cross-evaluation is complete (or timed out)
  EventId eval_timer;
  int answered = 0;  // participants and late agents answered
  std::size_t log_index = 0;
  long server_trajectories = 0;  // gradient strategies
};

}  // namespace fedrl
