#pragma once
// What the node loop reads and writes, as interfaces the core declares and
// hal/ (or the simulator, in-process) implements: the vehicle link (state and
// mission commands in; setpoints, status and heartbeat out) and the range
// sensor (scans in). The same node loop runs behind a CAN bus, in-process in
// the simulator, and in tests.
#include <cstdint>

#include "dqp/protocol/messages.hpp"
#include "dqp/scan.hpp"

namespace dqp {

// Counters a link keeps of what it could not deliver; they go out in the status.
struct LinkCounters {
  std::uint32_t rejected_frames = 0;  // unknown id, wrong length, value out of range
  std::uint32_t dropped_scans = 0;    // scans with a lost, repeated or corrupt segment
  bool bus_fault = false;             // the port reports error-passive, bus-off or failed sends
};

class VehicleLink {
 public:
  // Each returns true and fills its argument while there is something new;
  // never blocks.
  virtual bool poll_state(protocol::VehicleState& state) = 0;
  virtual bool poll_command(protocol::MissionCommand& command) = 0;
  virtual void send_setpoint(const protocol::SetpointMsg& setpoint) = 0;
  virtual void send_status(const protocol::PlannerStatus& status) = 0;
  virtual void send_heartbeat(const protocol::Heartbeat& heartbeat) = 0;
  virtual LinkCounters counters() const = 0;

 protected:
  ~VehicleLink() = default;
};

class RangeSensor {
 public:
  // Fills `scan` and returns true when a new sweep is there at time t (s);
  // never blocks.
  virtual bool poll(double t, Scan& scan) = 0;

 protected:
  ~RangeSensor() = default;
};

}  // namespace dqp
