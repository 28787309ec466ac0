// The flag decisions and the detector's response (SPEC 11, `defense.response`). Every decision
// (of the detector, or of the strategy's own rule, ComA's Alg. 3, when there is no detector) is
// recorded with the simulated time of the event that made it. The response carries a flag out:
//  - exclude: a flagged agent's update enters no aggregate (it still gets replies);
//  - interval (ComA-like): a newly flagged agent's interval becomes coma.high_comm, then doubles
//    at each of its updates still flagged; cleared, it returns to coma.low_comm.
// Example (interval, low 1, high 8): decisions flagged, flagged, cleared give intervals 8, 16, 1.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/time.hpp"
#include "federation/strategies/coma_rules.hpp"

namespace fedrl {

class Detector;
class Strategy;
class TraceSink;

enum class ResponseKind { kExclude, kInterval };

// A flag decision: at simulated time `time` (the event that made it), in round `round`, agent
// `agent` is flagged or not.
struct DetectionDecision {
  Time time;
  long round;
  int agent;
  bool flagged;
};

class Response {
 public:
  Response() = default;
  // `detector` null: the strategy's flags (Strategy::flags of the interval) are recorded and
  // nothing else is done (the strategy sets the intervals itself). A detector's flag changes are
  // traced as `flag_kind` events.
  Response(ResponseKind kind, const Detector* detector, const Strategy* strategy, ComaConfig coma,
           int n, TraceSink* trace, std::uint32_t flag_kind);

  // Records the flags of `agents` decided at time t in round k and carries them out; under
  // `interval` changes their entries of `comm` (the server's intervals). Returns whether some
  // interval changed.
  bool decide(Time t, long k, const std::vector<int>& agents, std::vector<int>& comm);
  // Records a decision the strategy made itself at time t in round k (fedpg_br's filter: agent j
  // excluded from the round's mean or not); traced like a detector's flag changes.
  void record(Time t, long k, int j, bool flagged);
  bool flagged(int j) const { return state_[static_cast<std::size_t>(j)] != 0; }
  // Whether agent j's update is kept out of every aggregate (flagged, response exclude).
  bool excluded(int j) const { return excludes_ && flagged(j); }
  const std::vector<DetectionDecision>& decisions() const { return decisions_; }

 private:
  const Detector* detector_ = nullptr;
  const Strategy* strategy_ = nullptr;
  ComaConfig coma_;
  bool excludes_ = false, intervals_ = false;
  TraceSink* trace_ = nullptr;
  std::uint32_t flag_kind_ = 0;
  std::vector<char> state_;
  std::vector<DetectionDecision> decisions_;
};

}  // namespace fedrl
