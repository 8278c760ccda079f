#pragma once
// The vehicle bus with the node's own LIDAR (dqp-node --lidar rplidar:DEV):
// state, commands and everything sent go over the bus link; scans come from
// the sensor instead, each stamped with the node time its sweep completed
// and posed where the vehicle was halfway through it. A sweep that took time
// (a turning head) is deskewed: each beam's return is placed where the
// vehicle was when the head measured it (a uniform turn, clockwise from the
// front) and seen again from the mid-turn pose, so a fast flight does not
// smear the walls; poses are interpolated between the states received. The
// sensor sits at the vehicle's centre facing its front. Scans the vehicle
// still sends on the bus are dropped, counted. No scan goes out before the
// first vehicle state.
// Allocation-free; single-threaded (the node loop's).
#include <cstdint>

#include <dqp/hal/pumped_link.hpp>
#include <dqp/hal/rplidar_sensor.hpp>

namespace dqp::hal {

class SensorVehicleLink final : public PumpedLink {
 public:
  // node_now_s: node time now (the bus link's clock, as its frames are stamped).
  using NodeClock = double (*)(const void* context);
  SensorVehicleLink(PumpedLink& bus, SweepSource& sensor, NodeClock node_now, const void* clock_context)
      : bus_(bus), sensor_(sensor), node_now_(node_now), clock_context_(clock_context) {}

  int pump(std::int64_t timeout_ns) override;
  bool poll(double up_to, NodeInput& input, Scan& scan) override;
  void send_setpoint(const protocol::SetpointMsg& s) override { bus_.send_setpoint(s); }
  void send_status(const protocol::PlannerStatus& s) override { bus_.send_status(s); }
  void send_heartbeat(const protocol::Heartbeat& h) override { bus_.send_heartbeat(h); }
  LinkCounters counters() const override { return bus_.counters(); }

  std::uint32_t sweeps_delivered() const { return delivered_; }
  // Where the vehicle was at node time t, from the states kept (the oldest or
  // the latest outside them). Needs at least one state.
  void pose_at(double t, Vec3& position, double& yaw) const;
  std::uint32_t bus_scans_dropped() const { return bus_scans_dropped_; }

 private:
  // The sweep `scan` (full circle) that ended at end_s after duration_s,
  // re-binned as seen from the pose at its middle, which it is given.
  void deskew(Scan& scan, double end_s, double duration_s);

  PumpedLink& bus_;
  SweepSource& sensor_;
  NodeClock node_now_;
  const void* clock_context_;
  // The latest states with their node times: a sweep's middle lies up to a
  // rotation back (0.2 s at 5 Hz: 10 states at 50 Hz).
  static constexpr int kStates = 32;
  protocol::VehicleState states_[kStates]{};
  double state_at_[kStates]{};
  int newest_ = -1, kept_ = 0;
  bool have_state_ = false;
  bool sweep_ready_ = false;
  double sweep_at_ = 0.0;
  std::uint32_t delivered_ = 0, bus_scans_dropped_ = 0;
  float deskewed_[Scan::kMaxBeams]{};
};

}  // namespace dqp::hal
