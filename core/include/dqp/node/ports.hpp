#pragma once
// What the node loop reads and writes, as interfaces the core declares and
// hal/ (or the simulator, in-process) implements: the vehicle link (state,
// mission commands and scans in, each with its arrival time; setpoints,
// status and heartbeat out). The same node loop runs behind a CAN bus,
// in-process in the simulator, on a recorded bus log, and in tests.
#include <cstdint>

#include <dqp/protocol/messages.hpp>
#include <dqp/map/scan.hpp>

namespace dqp {

// Counters a link keeps of what it could not deliver; they go out in the status.
struct LinkCounters {
  std::uint32_t rejected_frames = 0;  // unknown id, wrong length, value out of range
  std::uint32_t dropped_scans = 0;    // scans lost whole (their META lost or corrupt)
  std::uint32_t partial_scans = 0;    // scans taken with segments missing (their beams left out)
  std::uint32_t lost_frames = 0;      // frames lost to full receive queues
  std::uint32_t unauthentic_frames = 0;  // refused: MAC missing or wrong
  std::uint32_t stale_frames = 0;        // refused: authentic, not fresh (a replay)
  bool bus_fault = false;             // the port is not error-active (warning, passive, bus-off)
};

// One input from the vehicle side, stamped with the node time it arrived at
// (for a CAN frame: the kernel's receive time, so a bus log replays it
// exactly). A scan is delivered into the Scan the caller passes.
struct NodeInput {
  enum class Kind : std::uint8_t { kState, kCommand, kScan };
  Kind kind = Kind::kState;
  double time_s = 0.0;
  protocol::VehicleState state{};
  protocol::MissionCommand command{};
};

class VehicleLink {
 public:
  // The oldest input not yet taken that arrived at or before `up_to` (node
  // time, s), in arrival order; returns false when there is none (yet). Never
  // blocks. Scans are written to `scan`, which is left alone otherwise.
  [[nodiscard]] virtual bool poll(double up_to, NodeInput& input, Scan& scan) = 0;
  virtual void send_setpoint(const protocol::SetpointMsg& setpoint) = 0;
  virtual void send_status(const protocol::PlannerStatus& status) = 0;
  virtual void send_heartbeat(const protocol::Heartbeat& heartbeat) = 0;
  virtual LinkCounters counters() const = 0;

 protected:
  ~VehicleLink() = default;
};

// A source of scans by time: the simulated LIDAR (an in-process link reads it).
class RangeSensor {
 public:
  // Fills `scan` and returns true when a new sweep is there at time t (s);
  // never blocks.
  [[nodiscard]] virtual bool poll(double t, Scan& scan) = 0;

 protected:
  ~RangeSensor() = default;
};

}  // namespace dqp
