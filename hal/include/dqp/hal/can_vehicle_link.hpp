#pragma once
// The node's side of the vehicle bus: the core's VehicleLink and RangeSensor
// over one CanPort. Frames are decoded with the core's codec as they are
// read; scans are reassembled (ScanAssembler). What cannot be decoded is
// counted, never passed on. Allocation-free; single-threaded (the node loop's).
#include <cstdint>

#include "dqp/hal/can_port.hpp"
#include "dqp/node/ports.hpp"
#include "dqp/protocol/scan_transfer.hpp"

namespace dqp::hal {

class CanVehicleLink final : public VehicleLink, public RangeSensor {
 public:
  explicit CanVehicleLink(CanPort& port) : port_(port) {}

  // Waits up to timeout_ns for the first frame, then reads every frame queued.
  // Returns the frames read. The polls below only hand out what pump() read:
  // call it before each node-loop step.
  int pump(std::int64_t timeout_ns);

  bool poll_state(protocol::VehicleState& state) override;
  bool poll_command(protocol::MissionCommand& command) override;
  bool poll(double t, Scan& scan) override;
  void send_setpoint(const protocol::SetpointMsg& setpoint) override;
  void send_status(const protocol::PlannerStatus& status) override;
  void send_heartbeat(const protocol::Heartbeat& heartbeat) override;
  LinkCounters counters() const override;

  std::uint32_t send_failures() const { return send_failures_; }
  // Frames of our own messages seen on the bus (another node on the same bus).
  std::uint32_t foreign_node_frames() const { return foreign_; }

 private:
  void take(const CanFrame& f);
  void send(const CanFrame& f, Status encoded);

  static constexpr int kCommandQueue = 64;
  CanPort& port_;
  protocol::ScanAssembler scans_;
  bool scan_ready_ = false;
  Scan scan_{};
  bool state_ready_ = false;
  protocol::VehicleState state_{};
  protocol::MissionCommand commands_[kCommandQueue];
  int command_head_ = 0, command_count_ = 0;
  std::uint32_t rejected_ = 0, send_failures_ = 0, foreign_ = 0;
};

}  // namespace dqp::hal
