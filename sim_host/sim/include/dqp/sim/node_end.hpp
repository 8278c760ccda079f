#pragma once
// The node a simulated flight flies for, behind one interface, so that the
// flight loop (cmd_fly.cpp) is written once: the node loop in this process,
// in simulated time (InProcessNode), or dqp-node over a CAN bus, in real time
// (BusNode, the vehicle's end of the bus).
#include <nlohmann/json.hpp>

#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <dqp/hal/clock.hpp>
#include <dqp/hal/socketcan_port.hpp>
#include <dqp/host/options_cli.hpp>
#include <dqp/node/node_loop.hpp>
#include <dqp/sim/bus_vehicle.hpp>
#include <dqp/sim/lidar.hpp>
#include <dqp/sim/mission_picture.hpp>
#include <dqp/sim/quadrotor.hpp>
#include <dqp/sim/rplidar_device.hpp>

namespace dqp::sim {

struct PlanTimes {
  double min_ms = 0.0, mean_ms = 0.0, max_ms = 0.0;
  int cpu_jobs = 0;       // plan jobs timed for CPU (in-process only; a retried plan's attempts are one)
  double cpu_ms = 0.0;    // the planner thread's CPU over those jobs
};

class NodeEnd {
 public:
  virtual ~NodeEnd() = default;
  // One control tick at time t: the vehicle's state and a LIDAR scan reach the
  // node (neither while unplugged); `sp` becomes the setpoint to fly until the
  // next tick (unchanged while the node has said nothing yet).
  virtual void control(double t, const QuadState& s, bool unplugged, Setpoint& sp) = 0;
  // After each physics step that ends at `t`.
  virtual void after_step(double t) { (void)t; }
  virtual protocol::NodeMode mode() const = 0;
  // True once the node has the mission (flying it, or ended it).
  virtual bool took_mission() const = 0;
  // Times the node's reflex began to brake (over the bus: as its status last said).
  virtual std::uint32_t reflex_brakes() const = 0;
  // Appends a record of each plan the node made since the last call (`t`,
  // `where`: the time and the vehicle's position now).
  virtual void collect_plans(double t, const Vec3& where, std::vector<PlanRecord>& plans) = 0;
  virtual PlanTimes plan_times(const std::vector<PlanRecord>& plans) const = 0;
  // Why the node failed the mission, in its words.
  virtual std::string failure() const = 0;
  // The node's part of the mission report, after a flight of `t` seconds.
  virtual void report(double t, nlohmann::json& report) const = 0;
  // True when the mission's only plan found the goal inside an obstacle (bad
  // input: known in-process only).
  virtual bool goal_refused() const { return false; }
  // The node's line of the printed summary after a flight of `t` seconds ("" for none).
  virtual std::string summary(double t) const {
    (void)t;
    return {};
  }
};

// The node loop itself, stepped at each control tick; plans run inline and
// their thread CPU time is counted (the paper's CPU column).
class InProcessNode final : public NodeEnd {
 public:
  // `goal`: the go-to and start commands are queued at once.
  InProcessNode(NodeStorage& storage, host::PlannerSetup& setup, const NodeParams& params, RangeSensor& lidar,
                const Vec3& goal);
  ~InProcessNode() override;
  void control(double t, const QuadState& s, bool unplugged, Setpoint& sp) override;
  protocol::NodeMode mode() const override { return node_.mode(); }
  bool took_mission() const override { return node_.mission_started(); }
  std::uint32_t reflex_brakes() const override { return node_.reflex_brakes(); }
  void collect_plans(double t, const Vec3& where, std::vector<PlanRecord>& plans) override;
  PlanTimes plan_times(const std::vector<PlanRecord>& plans) const override;
  std::string failure() const override { return node_.failure_reason(); }
  void report(double t, nlohmann::json& report) const override;
  bool goal_refused() const override;

 private:
  class Link;
  class CpuTimedExecutor;
  std::unique_ptr<Link> link_;
  std::unique_ptr<CpuTimedExecutor> plans_;
  hal::SteadyClock clock_;
  NodeLoop node_;
  RangeSensor& lidar_;
  bool external_planner_;
};

struct BusNodeOptions {
  std::string interface;
  BusFaults faults;
  BusAuthentication auth;
  double node_wait_s = 10.0;
  bool quiet = false;
  std::string log_note;  // the report's bus.log
  // Non-empty: the node reads its own LIDAR, played by the simulator as an
  // RPLIDAR on a pseudo-terminal linked here; no scans go on the bus.
  std::string rplidar_pty;
};

// dqp-node over a CAN bus: this is the vehicle's end. It sends state, scans
// and the mission until the node has it, flies the node's setpoints, holds on
// its own when the node falls silent for 500 ms (the vehicle's failsafe), and
// keeps the simulation on the wall clock. `map` receives the same scans as
// the node, for the picture.
class BusNode final : public NodeEnd {
 public:
  // Opens the interface and waits for dqp-node's heartbeat; throws
  // host::InputError when either fails.
  // `world`: what the RPLIDAR device (--rplidar-pty) ray-casts.
  BusNode(const BusNodeOptions& o, SimulatedLidar& lidar, RayCaster& world, GridMap& map, const Vec3& goal);
  void control(double t, const QuadState& s, bool unplugged, Setpoint& sp) override;
  void after_step(double t) override;
  protocol::NodeMode mode() const override { return bus_->status.mode; }
  bool took_mission() const override { return took_mission_; }
  std::uint32_t reflex_brakes() const override { return bus_->status.reflex_brakes; }
  void collect_plans(double t, const Vec3& where, std::vector<PlanRecord>& plans) override;
  PlanTimes plan_times(const std::vector<PlanRecord>& plans) const override;
  std::string failure() const override;
  void report(double t, nlohmann::json& report) const override;
  std::string summary(double t) const override;

 private:
  bool node_has_mission() const;
  void vehicle_failsafe(double t, const QuadState& s, Setpoint& sp);

  BusNodeOptions options_;
  hal::SocketCanPort port_;
  std::unique_ptr<BusVehicle> bus_;
  SimulatedLidar& lidar_;
  std::unique_ptr<RplidarDevice> rplidar_;
  GridMap& map_;
  std::unique_ptr<Scan> scan_ = std::make_unique<Scan>();
  protocol::MissionCommand go_to_, go_;
  std::chrono::steady_clock::time_point wall0_;
  double next_command_ = 0.0, behind_s_ = 0.0;
  bool took_mission_ = false, holding_ = false;
  Vec3 hold_point_ = Vec3::Zero();
  int holds_ = 0, plans_seen_ = 0;
  std::deque<protocol::VehicleState> delayed_states_;  // --state-delay: measured, not yet sent
};

}  // namespace dqp::sim
