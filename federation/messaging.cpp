// The federation's messaging: sending its messages (protocol.hpp) and dispatching their deliveries.
#include "engine/check.hpp"
#include "federation/federation.hpp"
#include "federation/federation_impl.hpp"
#include "federation/protocol.hpp"
#include "network/network_model.hpp"

namespace fedrl {

std::uint64_t Federation::wire_bytes(std::uint64_t values) const {
  return values * cfg_.bytes_per_value + cfg_.header_bytes;
}

void Federation::send(int src, int dst, int kind, long round, Body body) {
  Message m;
  m.src = src;
  m.dst = dst;
  m.kind = kind;
  m.round = round;
  m.wire_bytes = wire_bytes(wire_values(kind, *body, initial_.size()));
  m.payload = std::move(body);
  sim_.trace().record(sim_.now(), k_send_, src, dst, static_cast<std::int64_t>(m.wire_bytes));
  net_.send(
      sim_, std::move(m), [this](const Message& msg) { on_message(msg); },
      [this](const Message& msg) {
        sim_.trace().record(sim_.now(), k_lost_, msg.src, msg.dst, msg.kind);
      });
}

void Federation::on_message(const Message& m) {
  // A delivery is an event of the network's: the scheduling rule (federation.hpp) is kept here.
  // Every handler but a reply's (which touches only its agent, never one with an episode in
  // progress) may read what deferred episodes change: they complete first.
  if (m.kind != kReply) sim_.complete_deferred();
  sim_.trace().record(sim_.now(), k_recv_, m.dst, m.src, m.kind);
  switch (m.kind) {
    case kUpdate:
      on_update(m);
      break;
    case kEvalResult:
      on_eval_result(m);
      break;
    case kDone: {
      const auto& p = *std::static_pointer_cast<const MessageBody>(m.payload);
      arrived_round_[m.src] = cfg_.episodes + 1L;  // past every round
      skipped(m.src, p.previous, cfg_.episodes + 1L);
      break;
    }
    case kEvalRequest:
      on_eval_request(m.dst, m);
      break;
    case kReply:
      on_reply(m.dst, m);
      break;
    default:
      FEDRL_CHECK(false && "unknown message kind");
  }
}

}  // namespace fedrl
