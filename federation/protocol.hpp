// The messages between the agents and the server (SPEC 8): their kinds and what they carry. A
// message's simulated size is computed from what it carries (wire_values x network.bytes_per_value
// + network.header_bytes), never from the size of its in-memory body:
//  - update (agent -> server): theta^- (an omniscient adversary's is filled when the server uses
//    it, with the size of the parameters), and in its header the round of the agent's previous
//    update;
//  - reply (server -> agent): theta^+ or nothing (its own parameters stand), with the weights
//    that produced it and the agent's communication interval from now on;
//  - evaluation request (server -> agent): another agent's policy to run;
//  - evaluation result (agent -> server): one reward;
//  - done (agent -> server): its last episode ended after its last update (round `previous`), so
//    no round after that one will get an update from it (the header alone).
#pragma once

#include <cstdint>

#include "agents/policy.hpp"
#include "federation/aggregation.hpp"

namespace fedrl {

enum MessageKind : int { kUpdate = 1, kReply = 2, kEvalRequest = 3, kEvalResult = 4, kDone = 5 };

struct MessageBody {
  bool has_theta = false;
  bool deferred = false;  // an omniscient adversary's update: theta is filled when it is used
  Params theta;
  SmoothingWeights weights;  // replies: the weights that produced theta
  int comm = 1;              // replies: the agent's communication interval from now on
  int batch = 0;             // replies (gradient strategies): the agent's next batch size
  long version = 0;          // replies (gradient strategies): the server's steps behind theta
  int target = -1;           // evaluation: whose policy theta is
  double reward = 0.0;       // evaluation result
  long previous = 0;         // updates: the round of the sender's previous update (0: none; the
                             // header carries it), so the server knows which rounds it skipped
};

// The number of values a message of `kind` carrying `body` puts on the wire; `params` is the size
// of the federation's parameter vector (what a deferred update will carry).
inline std::uint64_t wire_values(int kind, const MessageBody& body, Eigen::Index params) {
  if (body.has_theta) return static_cast<std::uint64_t>(body.deferred ? params : body.theta.size());
  return kind == kEvalResult ? 1 : 0;
}

}  // namespace fedrl
