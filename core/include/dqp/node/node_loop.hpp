#pragma once
// The node loop: the one place that turns the vehicle's state, LIDAR scans,
// mission commands and time into setpoints, status and heartbeat. OS-free and
// allocation-free; it runs unchanged in dqp-node (CAN bus, planner thread),
// in-process in dqp-sim fly (simulated time, plans inline) and in tests.
//
// Time: every input carries the node time it arrived at; step(now) takes
// the inputs and runs the periodic outputs and timeouts in time order up to
// `now`. Outputs run on a fixed grid of node time (whole heartbeat periods
// from the first step); each is computed from the inputs that arrived up to
// its own time, not from when step() happened to run. So the node's decisions
// follow message time: a log of its inputs, replayed, gives the same outputs.
// What wall time still decides is when a plan running on another thread is
// taken; each setpoint says how many had been (SetpointMsg::plans_taken).
//
// Call step() often (every frame received, and at least every setpoint
// period; next_event_s() says when the next output is due); it never blocks:
// plans go to the PlanExecutor, and while one runs the vehicle keeps getting
// setpoints on the checked part of its trajectory.
//
// Modes (protocol::NodeMode): idle until a goal list and START arrive;
// flying; holding (HOLD); failsafe: no vehicle state for input_timeout_s, or
// no scan while flying for scan_timeout_s -> hold at the last known position
// at once (a setpoint goes out at the timeout itself), resume when both are
// back; landing (LAND); reached (last waypoint); failed (no path).
#include <cstdint>

#include <dqp/mission/mission.hpp>
#include <dqp/node/ports.hpp>
#include <dqp/node/reflex.hpp>

namespace dqp {

struct NodeParams {
  MissionParams mission{};
  RefineParams refine{};
  double setpoint_period_s = 0.02;   // 50 Hz
  double heartbeat_period_s = 0.1;   // 10 Hz
  double status_period_s = 0.2;      // 5 Hz
  double input_timeout_s = 0.2;      // vehicle state older than this: failsafe hold
  // No scan for this long while flying: failsafe hold. Longer than the state's
  // timeout: scans come at 10 Hz, and on a lossy bus a scan's META may be lost.
  double scan_timeout_s = 0.5;
  double land_speed = 0.5;           // m/s, descent when landing
  ReflexParams reflex{};             // braking for what the latest scan shows ahead (reflex.hpp)
};

// The large objects the node works on; the caller owns them (static storage
// on the vehicle, the heap in the simulator).
struct NodeStorage {
  GridMap map;       // what the node has seen
  GridMap plan_map;  // the snapshot the running plan works on
  PlanOutput work;
  Mission mission;
  Scan scan;
  Reflex reflex;     // the latest scan's returns
};

class NodeLoop {
 public:
  // `storage.map` must be configured (its extent, resolution and safety) and
  // is usually all unknown. `clock` times plans and enforces their deadline
  // (may be null: no timing). Everything must outlive the loop.
  void configure(NodeStorage& storage, Planner& planner, PathRefiner& refiner, PlanExecutor& executor,
                 const Clock* clock, const NodeParams& params);

  // Runs everything up to node time `now` (s), in time order: the inputs
  // that arrived by then, the outputs and timeouts due by then. Inputs that
  // arrived before the first step's grid time are dropped. Cost: the scans'
  // ray casting, one mission update per setpoint period, a map copy when a
  // plan starts.
  void step(double now, VehicleLink& vehicle);
  // When the next output or timeout is due (node time, s); +inf before the first step.
  double next_event_s() const;

  protocol::NodeMode mode() const { return mode_; }
  const Mission& mission() const { return storage_->mission; }
  bool mission_started() const { return started_; }
  const GridMap& map() const { return storage_->map; }
  // Why the mission failed (mode kFailed), or "".
  const char* failure_reason() const { return mode_ == protocol::NodeMode::kFailed ? storage_->mission.failure_reason() : ""; }
  std::uint32_t scans_taken() const { return scans_; }
  std::uint32_t setpoints_sent() const { return setpoints_; }
  int waypoint() const { return waypoint_; }
  int waypoint_count() const { return waypoint_count_; }
  std::uint8_t faults() const { return faults_; }
  // Node time 0 as a UTC second, announced in the heartbeat (0: not set).
  void set_clock_origin(std::uint32_t utc_s) { clock_origin_s_ = utc_s; }
  // Times the failsafe hold was entered.
  int failsafe_entries() const { return failsafe_entries_; }
  // Times the reflex began to brake (each asked for a replan), and whether
  // the last setpoint braked.
  std::uint32_t reflex_brakes() const { return reflex_brakes_; }
  bool braking() const { return braking_; }

 private:
  void take_command(double now, const protocol::MissionCommand& c);
  void start_or_resume(double now);
  void fly_from_here(double now);  // mode kFlying: begin the mission, or replan it from the vehicle
  void hold_here(protocol::NodeMode mode);
  // Not inlined: the loop-step budget counts the instructions of this
  // function by its name (docs/budgets.md, loop_step_ms).
  [[gnu::noinline]] void take(const NodeInput& in);
  void check_inputs(double now);
  void run_due(double t, VehicleLink& vehicle);
  double next_timeout_s() const;
  // When the k-th output of that period is due.
  double grid_time(std::uint64_t k, double period) const;
  protocol::SetpointMsg next_setpoint(double now);
  // The reflex's say on a flying setpoint (counts a new braking, asks for a replan).
  void apply_reflex(protocol::SetpointMsg& out);
  bool off_trajectory() const;  // the vehicle is kOffTrajectory or more from where the mission has it
  void send_status(double now, VehicleLink& vehicle);

  NodeStorage* storage_ = nullptr;
  Planner* planner_ = nullptr;
  PathRefiner* refiner_ = nullptr;
  PlanExecutor* executor_ = nullptr;
  const Clock* clock_ = nullptr;
  NodeParams params_{};

  protocol::NodeMode mode_ = protocol::NodeMode::kIdle;
  protocol::NodeMode resume_mode_ = protocol::NodeMode::kIdle;  // what failsafe returns to
  bool started_ = false;
  bool have_state_ = false;
  bool start_pending_ = false;
  protocol::VehicleState state_{};
  double state_at_ = 0.0, scan_at_ = 0.0, land_at_ = 0.0;
  Vec3 hold_point_ = Vec3::Zero();
  double hold_yaw_ = 0.0;
  // Waypoints: the list flown, and the one being received (commands of one seq).
  Vec3 waypoints_[protocol::kMaxWaypoints];
  int waypoint_count_ = 0;
  int waypoint_ = 0;
  Vec3 incoming_[protocol::kMaxWaypoints];
  std::uint32_t incoming_mask_ = 0;
  int incoming_count_ = 0;
  int incoming_seq_ = -1;
  std::uint8_t command_seq_ = 0;
  std::uint8_t faults_ = 0;
  int failsafe_entries_ = 0;
  // The output grid: the k-th setpoint is due at start_time_ + k * period.
  double start_time_ = -1.0;
  std::uint64_t setpoint_k_ = 0, heartbeat_k_ = 0, status_k_ = 0;
  bool setpoint_now_ = false;  // failsafe entered: a hold setpoint at once
  double setpoint_now_at_ = 0.0;
  std::uint16_t heartbeats_ = 0;
  std::uint32_t clock_origin_s_ = 0;
  std::uint32_t scans_ = 0, setpoints_ = 0;
  std::uint32_t reflex_brakes_ = 0;
  bool braking_ = false;
  bool releasing_ = false;  // picking up speed again after a brake
  bool rejoining_ = false;  // let go off the trajectory: holding for a plan from the vehicle
  // Frames refused by authentication: the count last seen, and when it last grew.
  std::uint32_t refused_seen_ = 0;
  double refused_at_ = -1e9;
};

}  // namespace dqp
