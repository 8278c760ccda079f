#pragma once
// The node's side of the vehicle bus: the core's VehicleLink over one
// CanPort. pump() moves received frames into a fixed queue; poll() decodes
// them in arrival order with the core's codec, each stamped with its receive
// time on the node's clock, and reassembles scans (ScanAssembler). What cannot
// be decoded is counted, never passed on. With authentication set, every
// input must be authentic and fresh (what is not is counted and dropped
// before it is decoded) and the setpoints and heartbeat go out sealed.
// Allocation-free; single-threaded (the node loop's).
#include <cstdint>

#include <dqp/hal/can_port.hpp>
#include <dqp/hal/pumped_link.hpp>
#include <dqp/node/ports.hpp>
#include <dqp/protocol/authentication.hpp>
#include <dqp/protocol/scan_transfer.hpp>

namespace dqp::hal {

class CanVehicleLink final : public PumpedLink {
 public:
  // Frames read but not yet taken by the node loop. A flood beyond it stays
  // in the port's own queue (and is lost there when that fills, counted).
  static constexpr int kQueue = 512;

  explicit CanVehicleLink(CanPort& port) : port_(port) {}

  // Node time 0 as UTC microseconds: a frame received at T us arrived at node
  // time (T - origin) * 1e-6 s.
  void set_time_origin_us(std::int64_t origin_us) { origin_us_ = origin_us; }
  std::int64_t time_origin_us() const { return origin_us_; }
  // Seal what the node sends with `sealer`, take only what `verifier` finds
  // authentic (both the caller's, for the link's life). Without: CRC-only.
  void set_authentication(protocol::FrameSealer& sealer, protocol::FrameVerifier& verifier) {
    sealer_ = &sealer;
    verifier_ = &verifier;
  }

  // Waits up to timeout_ns for the first frame, then reads every frame queued
  // (up to the queue's room). Returns the frames read. poll() only hands out
  // what pump() read: call it before each node-loop step.
  int pump(std::int64_t timeout_ns) override;

  bool poll(double up_to, NodeInput& input, Scan& scan) override;
  void send_setpoint(const protocol::SetpointMsg& setpoint) override;
  void send_status(const protocol::PlannerStatus& status) override;
  void send_heartbeat(const protocol::Heartbeat& heartbeat) override;
  LinkCounters counters() const override;

  std::uint32_t send_failures() const { return send_failures_; }
  // Frames of our own messages seen on the bus (another node on the same bus).
  std::uint32_t foreign_node_frames() const { return foreign_; }

 private:
  double node_time(const CanFrame& f) const { return static_cast<double>(f.timestamp_us - origin_us_) * 1e-6; }
  // Decodes one frame; true when it makes an input.
  bool take(const CanFrame& f, NodeInput& input, Scan& scan);
  // Sends an encoded frame, sealed (when authenticating) at node time `time_s`.
  void send(CanFrame& f, Status encoded, double time_s);
  // False for an input authentication refuses (counted).
  bool authentic(const CanFrame& f);

  CanPort& port_;
  std::int64_t origin_us_ = 0;
  CanFrame queue_[kQueue];
  int head_ = 0, count_ = 0;
  protocol::ScanAssembler scans_;
  protocol::FrameSealer* sealer_ = nullptr;
  protocol::FrameVerifier* verifier_ = nullptr;
  std::uint32_t rejected_ = 0, send_failures_ = 0, foreign_ = 0, unauthentic_ = 0, stale_ = 0, orphan_scans_ = 0;
  bool have_orphan_ = false;
  std::uint16_t orphan_seq_ = 0;  // of the last segment whose META was not authentic
};

}  // namespace dqp::hal
