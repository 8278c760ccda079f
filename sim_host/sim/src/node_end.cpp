#include <dqp/sim/node_end.hpp>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <numeric>
#include <thread>

#include <dqp/hal/heap_watch.hpp>
#include <dqp/host/input_error.hpp>

namespace dqp::sim {

// The node loop's vehicle link when the node runs in-process: the simulator
// hands it the quadrotor's state, its LIDAR and commands at each control
// tick, in that order, and takes its setpoints directly.
class InProcessNode::Link final : public VehicleLink {
 public:
  // The inputs of the control tick at time t: the state (none while
  // unplugged) and the sensor to read (none while unplugged).
  void tick(double t, const protocol::VehicleState* state, RangeSensor* sensor) {
    t_ = t;
    if (state != nullptr) {
      state_ = *state;
      fresh_ = true;
    }
    sensor_ = sensor;
  }
  void command(const protocol::MissionCommand& c) { commands_.push_back(c); }
  bool poll(double up_to, NodeInput& in, Scan& scan) override {
    if (t_ > up_to) return false;
    in.time_s = t_;
    if (fresh_) {
      fresh_ = false;
      in.kind = NodeInput::Kind::kState;
      in.state = state_;
      return true;
    }
    if (sensor_ != nullptr) {
      RangeSensor* sensor = sensor_;
      sensor_ = nullptr;  // read once per tick
      if (sensor->poll(t_, scan)) {
        in.kind = NodeInput::Kind::kScan;
        return true;
      }
    }
    if (commands_.empty()) return false;
    in.kind = NodeInput::Kind::kCommand;
    in.command = commands_.front();
    commands_.pop_front();
    return true;
  }
  void send_setpoint(const protocol::SetpointMsg& m) override { setpoint = m; }
  void send_status(const protocol::PlannerStatus& m) override { status = m; }
  void send_heartbeat(const protocol::Heartbeat&) override {}
  LinkCounters counters() const override { return {}; }

  protocol::SetpointMsg setpoint;
  protocol::PlannerStatus status;

 private:
  double t_ = 0.0;
  protocol::VehicleState state_;
  bool fresh_ = false;
  RangeSensor* sensor_ = nullptr;
  std::deque<protocol::MissionCommand> commands_;
};

// Runs each plan on the caller's thread, like InlineExecutor, and adds up the
// thread CPU time the plans took: the planner's CPU, without the simulation
// or the node's map updates around it.
class InProcessNode::CpuTimedExecutor final : public PlanExecutor {
 public:
  void start(PlanJob& job) override {
    const double before = thread_cpu_ms();
    run_plan_job(job);
    cpu_ms += thread_cpu_ms() - before;
    ++jobs;
  }
  bool finished() override { return true; }
  double cpu_ms = 0.0;
  int jobs = 0;

 private:
  static double thread_cpu_ms() {
    timespec ts{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  }
};

InProcessNode::InProcessNode(NodeStorage& storage, host::PlannerSetup& setup, const NodeParams& params,
                             RangeSensor& lidar, const Vec3& goal)
    : link_(std::make_unique<Link>()), plans_(std::make_unique<CpuTimedExecutor>()), lidar_(lidar),
      external_planner_(setup.external != nullptr) {
  node_.configure(storage, setup.planner(), setup.set->refiner, *plans_, &clock_, params);
  link_->command({1, protocol::CommandAction::kGoto, 0, 1, goal});
  link_->command({1, protocol::CommandAction::kStart, 0, 0, Vec3::Zero()});
}

InProcessNode::~InProcessNode() = default;

void InProcessNode::control(double t, const QuadState& s, bool unplugged, Setpoint& sp) {
  const protocol::VehicleState vs{t, s.p, s.v, std::remainder(s.yaw(), 2.0 * M_PI)};
  link_->tick(t, unplugged ? nullptr : &vs, unplugged ? nullptr : &lidar_);
  if (external_planner_) {
    node_.step(t, *link_);  // an OMPL peer allocates per plan: outside the heap budget
  } else {
    const hal::HeapWatchScope node_takes_no_heap;  // the heap budget counts what the node loop allocates: 0
    node_.step(t, *link_);
  }
  sp.position = link_->setpoint.position;
  sp.velocity = link_->setpoint.velocity;
  sp.yaw = link_->setpoint.yaw;
}

void InProcessNode::collect_plans(double, const Vec3&, std::vector<PlanRecord>& plans) {
  if (!node_.mission_started()) return;
  const Mission& mission = node_.mission();
  while (static_cast<int>(plans.size()) < mission.plans()) {
    // Only the newest plan's output is still around; earlier failed attempts
    // of the same call show as events without a trajectory.
    PlanRecord rec;
    rec.event = mission.last_plan_event();
    const PlanReport& r = mission.last_plan().report;
    if (static_cast<int>(plans.size()) + 1 == mission.plans()) {
      rec.episodes = r.episodes;
      rec.window = r.window;
      rec.complexity = r.complexity;
      rec.rewards.assign(r.rewards.begin(), r.rewards.end());
      if (rec.event.ok)
        for (const auto& s : mission.last_plan().trajectory) rec.trajectory.push_back(s.position);
    }
    plans.push_back(std::move(rec));
  }
}

PlanTimes InProcessNode::plan_times(const std::vector<PlanRecord>&) const {
  if (!node_.mission_started()) return {};
  const Mission& m = node_.mission();
  return {m.plan_ms_min(), m.plan_ms_mean(), m.plan_ms_max(), plans_->jobs, plans_->cpu_ms};
}

void InProcessNode::report(double, nlohmann::json& report) const {
  if (plans_->jobs > 0)
    report["plan_cpu_ms"] = {{"total", plans_->cpu_ms},
                             {"per_plan", plans_->cpu_ms / plans_->jobs},
                             {"jobs", plans_->jobs}};  // a retried plan's attempts are one job
  report["node"] = "in-process";
  report["new_obstacle_cells"] = node_.mission_started() ? node_.mission().new_obstacle_cells() : 0;
  report["failsafe_holds"] = node_.failsafe_entries();
  report["reflex_brakes"] = node_.reflex_brakes();
}

bool InProcessNode::goal_refused() const {
  return node_.mission_started() && node_.mission().plans() == 1 &&
         node_.mission().last_plan_event().status == Status::kGoalInvalid;
}

BusNode::BusNode(const BusNodeOptions& o, SimulatedLidar& lidar, RayCaster& world, GridMap& map, const Vec3& goal)
    : options_(o), lidar_(lidar), map_(map), go_to_{1, protocol::CommandAction::kGoto, 0, 1, goal},
      go_{1, protocol::CommandAction::kStart, 0, 0, Vec3::Zero()} {
  // The device before the wait: the node opens it when it starts.
  if (!o.rplidar_pty.empty()) rplidar_ = std::make_unique<RplidarDevice>(o.rplidar_pty, lidar.params(), world);
  char why[256];
  if (!port_.open(o.interface.c_str(), why, sizeof why)) throw host::InputError(std::string("--bus: ") + why);
  bus_ = std::make_unique<BusVehicle>(port_, o.faults, o.auth);
  if (!o.quiet) std::fprintf(stderr, "dqp-sim fly: waiting for dqp-node's heartbeat on %s\n", o.interface.c_str());
  // The node talks to its device (health, scan start) before the flight begins.
  const auto serve_device = [this]() {
    if (rplidar_) rplidar_->serve_requests(0.0);
  };
  if (!bus_->wait_for_node(o.node_wait_s, serve_device)) {
    char msg[160];
    std::snprintf(msg, sizeof msg, "--bus %s: no heartbeat from dqp-node within %g s (is it running on this bus?)",
                  o.interface.c_str(), o.node_wait_s);
    throw host::InputError(msg);
  }
  bus_->setpoint_at = bus_->heartbeat_at = 0.0;  // the node's 500 ms start now
}

bool BusNode::node_has_mission() const {
  return bus_->statuses > 0 && bus_->status.command_seq == go_.seq && bus_->status.mode != protocol::NodeMode::kIdle;
}

void BusNode::control(double t, const QuadState& s, bool unplugged, Setpoint& sp) {
  if (t == 0.0) wall0_ = std::chrono::steady_clock::now();
  if (!unplugged) delayed_states_.push_back({t, s.p, s.v, std::remainder(s.yaw(), 2.0 * M_PI)});
  while (!delayed_states_.empty() && delayed_states_.front().time_s + options_.faults.state_delay_s <= t + 1e-9) {
    bus_->send_state(delayed_states_.front());
    delayed_states_.pop_front();
  }
  if (rplidar_ && !unplugged) rplidar_->step(t, s.p, s.yaw());
  if (!unplugged && lidar_.poll(t, *scan_)) {
    if (!rplidar_) bus_->send_scan(*scan_);
    integrate_scan(map_, *scan_);  // the picture's map: the same scans the node got (the device's, as a sweep)
  }
  // The mission goes out until the node's status shows it taken, and again
  // whenever a node shows up without it (one that restarted).
  if (!node_has_mission() && t >= next_command_) {
    bus_->send_command(go_to_);
    bus_->send_command(go_);
    next_command_ = t + 0.5;
  }
  bus_->attack(t);
  bus_->pump(t);
  if (node_has_mission()) took_mission_ = true;
  vehicle_failsafe(t, s, sp);
}

// The vehicle's own failsafe: no setpoint or heartbeat for 500 ms -> hold.
void BusNode::vehicle_failsafe(double t, const QuadState& s, Setpoint& sp) {
  const bool node_silent = bus_->node_silent(t);
  if (node_silent && !holding_) {
    holding_ = true;
    if (bus_->setpoints > 0) ++holds_;  // before the first setpoint it simply hovers
    hold_point_ = s.p;
  }
  if (!node_silent) holding_ = false;
  if (holding_) {
    sp = Setpoint{};
    sp.position = hold_point_;
    sp.yaw = s.yaw();
  } else if (bus_->setpoints > 0) {
    sp.position = bus_->setpoint.position;
    sp.velocity = bus_->setpoint.velocity;
    sp.yaw = bus_->setpoint.yaw;
  }
}

void BusNode::after_step(double t) {
  // Real time: the node runs on the wall clock.
  const auto due = wall0_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t));
  const auto now = std::chrono::steady_clock::now();
  if (now < due) std::this_thread::sleep_until(due);
  else behind_s_ = std::max(behind_s_, std::chrono::duration<double>(now - due).count());
  bus_->flood(t);
  bus_->pump(t);
}

void BusNode::collect_plans(double t, const Vec3& where, std::vector<PlanRecord>& plans) {
  add_plans_from_status(bus_->status, t, where, plans_seen_, plans);
}

PlanTimes BusNode::plan_times(const std::vector<PlanRecord>& plans) const {
  std::vector<double> ms;
  for (const auto& p : plans)
    if (p.event.plan_ms > 0) ms.push_back(p.event.plan_ms);
  if (ms.empty()) return {};
  return {*std::min_element(ms.begin(), ms.end()), std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size(),
          *std::max_element(ms.begin(), ms.end())};
}

std::string BusNode::failure() const {
  return "dqp-node reports the mission failed (mode failed; its own report says why)";
}

void BusNode::report(double t, nlohmann::json& report) const {
  report["node"] = "dqp-node over CAN bus " + options_.interface;
  report["reflex_brakes"] = bus_->status.reflex_brakes;
  nlohmann::json b = bus_->statistics(std::max(t, 1e-3));
  b["interface"] = options_.interface;
  b["vehicle_holds"] = holds_;  // times setpoints or heartbeat stopped for 500 ms
  b["simulation_behind_wall_clock_max_s"] = behind_s_;
  b["node_status"] = {{"rejected_frames", bus_->status.rejected_frames},
                      {"dropped_scans", bus_->status.dropped_scans},
                      {"unauthentic_frames", bus_->status.unauthentic_frames},
                      {"stale_frames", bus_->status.stale_frames},
                      {"deadline_overruns", bus_->status.deadline_overruns},
                      {"plans", bus_->status.plans},
                      {"scans", bus_->status.scans}};
  if (!options_.log_note.empty()) b["log"] = options_.log_note;
  report["bus"] = b;
}

std::string BusNode::summary(double t) const {
  char line[400];
  std::snprintf(line, sizeof line,
                "bus %s: load %.1f %% of 1/5 Mbit/s CAN FD, largest setpoint gap %.1f ms, %ld setpoints, vehicle holds %d, "
                "node rejected %u frames, dropped %u scans, %u deadline overruns\n",
                options_.interface.c_str(), bus_->load_percent(std::max(t, 1e-3)),
                bus_->largest_setpoint_gap_s * 1e3, bus_->setpoints, holds_, bus_->status.rejected_frames,
                bus_->status.dropped_scans, static_cast<unsigned>(bus_->status.deadline_overruns));
  return line;
}

}  // namespace dqp::sim
