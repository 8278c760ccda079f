#pragma once
// dqp-replay: a recorded bus log (candump -L) through the same node
// loop, codec and link as on the vehicle, without a bus. The node's inputs
// (vehicle state, scans, commands) are fed at their recorded receive times;
// the setpoints and status it sends are written out and compared with the
// ones it sent in flight. See docs/node.md, "Replaying a flight".
#include <optional>
#include <string>

#include <dqp/node/node_loop.hpp>
#include <dqp/protocol/authentication.hpp>

namespace dqp::tools {

struct ReplayOptions {
  std::string log;     // candump -L log of the flight
  std::string out;     // the replayed node's frames (candump -L), "" for none
  std::string report;  // the replay's findings (JSON), "" for stderr only
  bool quiet = false;
  // The flight's bus key: the inputs verified and the outputs sealed as in
  // flight (none: an --insecure flight's log).
  std::optional<protocol::BusKey> key;
  double clock_skew_ms = 100.0;
};

// `storage.map` is configured as for flight (all unknown); the planner and
// parameters are the flight's. Returns 0 when every replayed setpoint equals
// the recorded one, 1 when some differ (the report says which and why), and
// throws InputError on a log it cannot use.
int replay(const ReplayOptions& o, const char* board, NodeStorage& storage, Planner& planner, PathRefiner& refiner,
           const NodeParams& params);

}  // namespace dqp::tools
