#pragma once
// The vehicle's end of the CAN bus in `dqp-sim fly --bus`: what a flight
// controller does on the bus that dqp-node flies for. It sends the vehicle's
// state, the LIDAR's scans and the mission commands, takes the node's
// setpoints, status and heartbeat, keeps the bus statistics of the run, and,
// for the fault tests, damages the traffic on purpose. With a bus key it seals
// what it sends and obeys only authentic, fresh setpoints and heartbeats
// (protocol/authentication.hpp); for the attack test it also plays a rogue
// sender.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <random>

#include <dqp/hal/can_port.hpp>
#include <dqp/map/scan.hpp>
#include <dqp/protocol/authentication.hpp>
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
  // The rogue sender (needs a key): at attack_at, a forged go-to toward
  // attack_goal, an unsigned one, a forged state and a forged scan; then for a
  // second forged states at the bus's full rate; then replays of a captured
  // start and a captured land.
  double attack_at = -1.0;
  Vec3 attack_goal = Vec3::Zero();
  // The vehicle state goes out this long after it was measured (a slow
  // flight-controller link; the state keeps its own time).
  double state_delay_s = 0.0;
  std::uint64_t seed = 1;
};

// The vehicle end's authentication: a bus key (none: CRC-only frames, what
// --insecure flies) and how far its clock may be from the node's.
struct BusAuthentication {
  std::optional<protocol::BusKey> key;
  double clock_skew_s = 0.1;
};

class BusVehicle {
 public:
  BusVehicle(hal::CanPort& port, const BusFaults& faults, const BusAuthentication& auth = {});

  // Unknown frames at the bus's full rate while the flood lasts: as many
  // 64-byte frames as fit the time since the last call at 1 / 5 Mbit/s.
  void flood(double t);
  void send_state(const protocol::VehicleState& s);
  void send_scan(const Scan& scan);
  void send_command(const protocol::MissionCommand& c);
  // The rogue sender's frames due at time t (BusFaults::attack_at).
  void attack(double t);
  // Reads everything queued; `t` is the simulated time (= wall time when paced).
  void pump(double t);
  // The vehicle's failsafe condition: no (authentic) setpoint or heartbeat for 500 ms.
  bool node_silent(double t) const { return t - setpoint_at > 0.5 || t - heartbeat_at > 0.5; }
  // Waits (wall time) for the node's first heartbeat; `while_waiting` runs
  // every 50 ms or sooner (a device the node talks to meanwhile).
  [[nodiscard]] bool wait_for_node(double seconds, const std::function<void()>& while_waiting = {});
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
  // The node's frames refused: MAC missing or wrong, or not fresh.
  long refused_unauthentic = 0, refused_stale = 0;
  // What the rogue sent: frames the node must count as unauthentic (and the
  // segments of the forged scan among them), and replays it must count stale.
  long attack_forged = 0, attack_forged_segments = 0, attack_replayed = 0;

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
  void seal(CanFrame& f);
  void send(CanFrame f);       // seal, then transmit
  void transmit(const CanFrame& f);  // with the faults: lost, damaged or put on the bus
  void put(const CanFrame& f);
  // Rogue frames: signed with a key that is not the bus key.
  void send_forged(CanFrame f);
  void forged_state_flood(double t);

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
  std::optional<protocol::FrameSealer> sealer_;
  std::optional<protocol::FrameVerifier> verifier_;
  std::optional<protocol::FrameSealer> rogue_;
  std::optional<CanFrame> captured_start_, captured_land_;
  int attack_stage_ = 0;
  double attack_flood_until_ = 0.0;
};

}  // namespace dqp::sim
