#pragma once
// One way from a received frame to a typed message: match the identifier,
// decode, hand the message over. Every reader of the bus uses it (the node's
// CAN link, the simulator's vehicle end, dqp-replay, dqp-sim draw-log).
//
// The handler says what it takes by its overloads: `on(const VehicleState&)`,
// `on(const SetpointMsg&)`, ... for the typed messages, and
// `on_scan_frame(const CanFrame&)` for SCAN_META and SCAN_DATA, which go to a
// ScanAssembler whole (a scan is a transfer, not one message). A message the
// handler has no overload for is not decoded.
//
// Cost: one decode (the message's CRC-32C and its signals) for a frame the
// handler takes, nothing for one it ignores. No state, no allocation.
#include <dqp/protocol/messages.hpp>

namespace dqp::protocol {

enum class Dispatched {
  kTaken,     // decoded and handed to the handler
  kIgnored,   // a message of the protocol the handler does not take (not decoded)
  kRejected,  // the handler takes it, but the frame does not decode (length, CRC, range)
  kUnknown,   // an identifier the protocol does not use
};

namespace detail {

template <class Message, class Handler>
Dispatched decode_for(const CanFrame& frame, Handler& handler) {
  if constexpr (requires(const Message& m) { handler.on(m); }) {
    Message m;
    if (decode(frame, m) != Status::kOk) return Dispatched::kRejected;
    handler.on(m);
    return Dispatched::kTaken;
  } else {
    return Dispatched::kIgnored;
  }
}

}  // namespace detail

template <class Handler>
Dispatched dispatch(const CanFrame& frame, Handler& handler) {
  switch (frame.id) {
    case kSetpointId: return detail::decode_for<SetpointMsg>(frame, handler);
    case kHeartbeatId: return detail::decode_for<Heartbeat>(frame, handler);
    case kPlannerStatusId: return detail::decode_for<PlannerStatus>(frame, handler);
    case kVehicleStateId: return detail::decode_for<VehicleState>(frame, handler);
    case kMissionCommandId: return detail::decode_for<MissionCommand>(frame, handler);
    case kScanMetaId:
    case kScanDataId:
      if constexpr (requires { handler.on_scan_frame(frame); }) {
        handler.on_scan_frame(frame);
        return Dispatched::kTaken;
      } else {
        return Dispatched::kIgnored;
      }
    default: return Dispatched::kUnknown;
  }
}

}  // namespace dqp::protocol
