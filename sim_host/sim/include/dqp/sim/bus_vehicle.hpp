#pragma once
// The vehicle's end of the CAN bus in `dqp-sim fly --bus`: what a flight
// controller does on the bus that dqp-node flies for. It sends the vehicle's
// state, the LIDAR's scans and the mission commands, takes the node's
// setpoints, status and heartbeat, keeps the bus statistics of the run, and,
// for the fault tests, damages the traffic on purpose.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <random>

#include <dqp/hal/can_port.hpp>
#include <dqp/map/scan.hpp>
#include <dqp/protocol/messages.hpp>
#include <dqp/protocol/scan_transfer.hpp>

namespace dqp::sim {

// What the vehicle's end does to the traffic: it loses frames at random both
// ways, damages some of its own (a bit flipped in the payload or in its CRC,
// a wrong length, an unknown identifier), and floods the bus with unknown
// frames. Seeded: a run is repeatable.
struct BusFaults {
  double drop = 0.0, corrupt = 0.0;
  double flood_at = -1.0, flood_for = 0.0;
  std::uint64_t seed = 1;
};

class BusVehicle {
 public:
  BusVehicle(hal::CanPort& port, const BusFaults& faults);

  // Unknown frames at the bus's full rate while the flood lasts: as many
  // 64-byte frames as fit the time since the last call at 1 / 5 Mbit/s.
  void flood(double t);
  void send_state(const protocol::VehicleState& s);
  void send_scan(const Scan& scan);
  void send_command(const protocol::MissionCommand& c);
  // Reads everything queued; `t` is the simulated time (= wall time when paced).
  void pump(double t);
  // Waits (wall time) for the node's first heartbeat.
  [[nodiscard]] bool wait_for_node(double seconds);
  // Frames per second of each message, the bus load, the largest setpoint
  // gap and the injected faults, over `duration_s` (the report's "bus").
  nlohmann::json statistics(double duration_s) const;
  // The share of the bus's time the frames seen so far took, in %.
  double load_percent(double duration_s) const;

  // What the node last said, and when (simulated time).
  protocol::SetpointMsg setpoint;
  protocol::PlannerStatus status;
  protocol::Heartbeat heartbeat;
  double setpoint_at = -1e9, heartbeat_at = -1e9, largest_setpoint_gap_s = 0.0;
  long setpoints = 0, heartbeats = 0, statuses = 0;
  long dropped_tx = 0, dropped_rx = 0, corrupted = 0, flooded = 0;

  // The dispatcher's handler (protocol/dispatch.hpp): the node's outputs.
  void on(const protocol::SetpointMsg& m);
  void on(const protocol::Heartbeat& m);
  void on(const protocol::PlannerStatus& m);

 private:
  struct Count {
    long frames = 0;
    double busy_s = 0.0;
  };
  void count(const CanFrame& f);
  bool lose();
  void damage(CanFrame& f);
  void send(CanFrame f);
  void put(const CanFrame& f);

  hal::CanPort& port_;
  BusFaults faults_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  double flood_until_ = 0.0;
  double pump_t_ = 0.0;  // the time of the frames pump() is reading
  std::uint16_t scan_seq_ = 0;
  CanFrame frames_[protocol::kMaxScanFrames];
  std::map<std::uint32_t, Count> counts_;
  long send_failures_ = 0;
};

}  // namespace dqp::sim
