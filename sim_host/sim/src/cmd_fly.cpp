// dqp-sim fly: the online mission. The UAV starts knowing nothing; the
// simulated LIDAR (hal/) maps the world as it flies; the node loop (core/)
// replans when the remaining trajectory collides; a quadrotor model with a
// cascaded controller flies its setpoints. In-process the node loop runs here,
// in simulated time; with --bus the simulator is the vehicle on a CAN bus and
// a separate dqp-node plans, in real time.
#include <unistd.h>

#include <deque>
#include <map>
#include <span>
#include <numeric>
#include <random>
#include <thread>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iomanip>

#include <dqp/sim/cli_common.hpp>
#include <dqp/sim/commands.hpp>
#include <dqp/hal/heap_watch.hpp>
#include <dqp/hal/clock.hpp>
#include <dqp/hal/socketcan_port.hpp>
#include <dqp/node/node_loop.hpp>
#include <dqp/protocol/scan_transfer.hpp>
#include <dqp/sim/lidar.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/sim/mission_picture.hpp>
#include <dqp/sim/outputs.hpp>
#include <dqp/sim/sim_planners.hpp>
#include <dqp/sim/quadrotor.hpp>

namespace dqp::sim {

namespace {

constexpr double kPhysicsHz = 400.0;   // RK4 step
constexpr double kControlHz = 50.0;    // mission update and trace rows

class TruthCaster final : public RayCaster {
 public:
  explicit TruthCaster(const TruthMap& t) : truth_(t) {}
  double cast(double x, double y, double angle, double max_range) const override {
    return truth_.raycast(x, y, angle, max_range);
  }

 private:
  const TruthMap& truth_;
};

class QuadPose final : public PoseSource {
 public:
  explicit QuadPose(const Quadrotor& q) : quad_(q) {}
  Vec3 position() const override { return quad_.state().p; }
  double yaw() const override { return quad_.state().yaw(); }

 private:
  const Quadrotor& quad_;
};

// The node loop's vehicle link when the node runs in-process: the simulator
// hands it the quadrotor's state, its LIDAR and commands at each control
// tick, in that order, and takes its setpoints directly.
class InProcessLink final : public VehicleLink {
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

// What the vehicle's end of the bus does to the traffic, for the fault tests:
// it loses frames at random both ways, damages some of its own (a bit flipped
// in the payload or in its CRC, a wrong length, an unknown identifier), and
// floods the bus with unknown frames. Seeded: a run is repeatable.
struct BusFaults {
  double drop = 0.0, corrupt = 0.0;
  double flood_at = -1.0, flood_for = 0.0;
  std::uint64_t seed = 1;
};

// The vehicle's end of the CAN bus: sends state, scans and commands, takes
// setpoints, status and heartbeat, and keeps the bus statistics of the run.
class BusVehicle {
 public:
  BusVehicle(hal::CanPort& port, const BusFaults& faults) : port_(port), faults_(faults), rng_(faults.seed * 7919 + 17) {}

  // Unknown frames at the bus's full rate while the flood lasts: as many
  // 64-byte frames as fit the time since the last call at 1 / 5 Mbit/s.
  void flood(double t) {
    if (faults_.flood_at < 0 || t < faults_.flood_at || t >= faults_.flood_at + faults_.flood_for) {
      flood_until_ = t;
      return;
    }
    CanFrame f;
    f.id = 0x7FF;  // no message of the protocol: lowest priority
    f.flags = CanFrame::kFd | CanFrame::kBitRateSwitch;
    f.len = 64;
    const double each = protocol::frame_time_s(f, 1e6, 5e6);
    for (; flood_until_ + each <= t; flood_until_ += each) {
      for (auto& b : f.data) b = static_cast<std::uint8_t>(rng_());
      put(f);
      ++flooded;
    }
  }

  void send_state(const protocol::VehicleState& s) {
    CanFrame f;
    if (protocol::encode(s, f) == Status::kOk) send(f);
  }
  void send_scan(const Scan& scan) {
    std::size_t n = 0;
    if (protocol::scan_to_frames(scan, scan_seq_++, frames_, protocol::kMaxScanFrames, n) != Status::kOk) return;
    for (std::size_t i = 0; i < n; ++i) send(frames_[i]);
  }
  void send_command(const protocol::MissionCommand& c) {
    CanFrame f;
    if (protocol::encode(c, f) == Status::kOk) send(f);
  }
  // Reads everything queued; `t` is the simulated time (= wall time when paced).
  void pump(double t) {
    CanFrame f;
    while (port_.receive(f, 0) == hal::CanResult::kOk) {
      count(f);
      if (lose()) {  // lost on its way to the vehicle
        ++dropped_rx;
        continue;
      }
      if (f.id == protocol::kSetpointId && protocol::decode(f, setpoint) == Status::kOk) {
        if (setpoints > 0) largest_setpoint_gap_s = std::max(largest_setpoint_gap_s, t - setpoint_at);
        setpoint_at = t;
        ++setpoints;
      } else if (f.id == protocol::kHeartbeatId && protocol::decode(f, heartbeat) == Status::kOk) {
        heartbeat_at = t;
        ++heartbeats;
      } else if (f.id == protocol::kPlannerStatusId && protocol::decode(f, status) == Status::kOk) {
        ++statuses;
      }
    }
  }
  // Waits (wall time) for the node's first heartbeat.
  bool wait_for_node(double seconds) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    CanFrame f;
    while (std::chrono::steady_clock::now() < until) {
      if (port_.receive(f, 50'000'000) != hal::CanResult::kOk) continue;
      count(f);
      if (f.id == protocol::kHeartbeatId) return true;
    }
    return false;
  }
  nlohmann::json statistics(double duration_s) const {
    nlohmann::json per = nlohmann::json::object();
    double busy = 0.0;
    for (const auto& [id, c] : counts_) {
      const protocol::MessageDef* def = protocol::find_message(id);
      char name[32];
      std::snprintf(name, sizeof name, "0x%03X", id);
      per[def ? def->name : name] = c.frames / duration_s;
      busy += c.busy_s;
    }
    return {{"frames_per_s", per},
            {"bus_load_percent", 100.0 * busy / duration_s},
            {"bit_rates", "1 Mbit/s nominal, 5 Mbit/s data (BRS); stuff bits not counted"},
            {"largest_setpoint_gap_ms", largest_setpoint_gap_s * 1e3},
            {"setpoint_gap_resolution_ms", 2.5},
            {"send_failures", send_failures_},
            {"injected_faults", {{"dropped_to_node", dropped_tx}, {"dropped_to_vehicle", dropped_rx},
                                 {"corrupted", corrupted}, {"flood_frames", flooded}}}};
  }
  long dropped_tx = 0, dropped_rx = 0, corrupted = 0, flooded = 0;

  protocol::SetpointMsg setpoint;
  protocol::PlannerStatus status;
  protocol::Heartbeat heartbeat;
  double setpoint_at = -1e9, heartbeat_at = -1e9, largest_setpoint_gap_s = 0.0;
  long setpoints = 0, heartbeats = 0, statuses = 0;

 private:
  struct Count {
    long frames = 0;
    double busy_s = 0.0;
  };
  void count(const CanFrame& f) {
    Count& c = counts_[f.id];
    ++c.frames;
    c.busy_s += protocol::frame_time_s(f, 1e6, 5e6);
  }
  bool lose() { return faults_.drop > 0 && unit_(rng_) < faults_.drop; }
  // One of four kinds of damage, in turn at random.
  void damage(CanFrame& f) {
    static constexpr std::uint8_t kShorter[] = {8, 12, 16, 20, 24, 32, 48};
    switch (rng_() % 4) {
      case 0: f.data[rng_() % (f.len - 4)] ^= static_cast<std::uint8_t>(1u << (rng_() % 8)); break;  // payload bit
      case 1: f.data[f.len - 1 - rng_() % 4] ^= static_cast<std::uint8_t>(1u << (rng_() % 8)); break;  // CRC bit
      case 2: {  // a valid CAN FD length, but not this message's
        std::uint8_t len = kShorter[rng_() % (sizeof kShorter)];
        if (len >= f.len) len = 8;
        f.len = len;
        break;
      }
      default: f.id = 0x400 + static_cast<std::uint32_t>(rng_() % 0x100); break;  // an identifier no message has
    }
  }
  void send(CanFrame f) {
    if (lose()) {  // lost on its way to the node
      ++dropped_tx;
      return;
    }
    if (faults_.corrupt > 0 && unit_(rng_) < faults_.corrupt) {
      damage(f);
      ++corrupted;
    }
    put(f);
  }
  void put(const CanFrame& f) {
    // vcan never refuses for long: wait a little rather than lose the frame.
    for (int attempt = 0; attempt < 50; ++attempt) {
      const hal::CanResult r = port_.send(f);
      if (r == hal::CanResult::kOk) {
        count(f);
        return;
      }
      if (r != hal::CanResult::kWouldBlock) break;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    ++send_failures_;
  }

  hal::CanPort& port_;
  BusFaults faults_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  double flood_until_ = 0.0;
  std::uint16_t scan_seq_ = 0;
  CanFrame frames_[protocol::kMaxScanFrames];
  std::map<std::uint32_t, Count> counts_;
  long send_failures_ = 0;
};

}  // namespace

namespace {

// The vehicle's range sensor. The paper's is modelled as the most beams a
// scan holds (0.18 degree apart: a 0.5 m trunk 100 m away still takes two),
// reaching the far corner of the world, with neither noise nor dropouts.
LidarParams lidar_params(const FlyArgs& a, const TruthMap& truth) {
  LidarParams lp;
  lp.rate_hz = a.lidar_rate;
  lp.seed = a.planner.seed;
  if (a.sensor == "paper") {
    const FlyArgs defaults;
    if (a.beams != defaults.beams || a.lidar_range != defaults.lidar_range || a.lidar_noise != defaults.lidar_noise ||
        a.lidar_dropout != defaults.lidar_dropout)
      throw host::InputError("--sensor paper sees every obstacle in line of sight, without noise or range limit: it takes no "
                       "--beams, --lidar-range, --lidar-noise or --lidar-dropout");
    lp.beams = Scan::kMaxBeams;
    lp.range_max = std::hypot(truth.size_x(), truth.size_y());
    lp.noise_sigma = 0.0;
    lp.dropout = 0.0;
    return lp;
  }
  lp.beams = a.beams;
  lp.range_max = a.lidar_range;
  lp.noise_sigma = a.lidar_noise;
  lp.dropout = a.lidar_dropout;
  return lp;
}

// Runs each plan on the caller's thread, like InlineExecutor, and adds up the
// thread CPU time the plans took: the planner's CPU, without the simulation
// or the node's map updates around it (the paper's CPU column).
class CpuTimedExecutor final : public PlanExecutor {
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

}  // namespace

int run_fly(const FlyArgs& a, nlohmann::json& report, bool print) {
  const MapSource src = load_map_source(a.world);
  Vec3 start, goal;
  resolve_endpoints(src, a.start, a.goal, start, goal);
  auto require = [](bool ok, const std::string& why) {
    if (!ok) throw host::InputError(why);
  };
  host::check_flight_options(a.flight);
  check_vehicle_options(a);
  host::PlannerSetup setup;
  configure_sim_planners(a.planner, setup);
  // The planner keeps `margin` beyond the robot radius: room for tracking error.
  // Collisions are judged against the truth with the robot radius alone.
  const SafetyParams safety = planning_safety(setup, a.flight);
  if (a.sensor == "lidar" && a.lidar_range <= safety.robot_radius) {
    char why[160];
    std::snprintf(why, sizeof why, "--lidar-range must exceed robot radius + margin (%.2f m): obstacles would be seen only inside it",
                  safety.robot_radius);
    throw host::InputError(why);
  }
  auto node_storage = std::make_unique<NodeStorage>();
  GridMap& map = node_storage->map;  // in-process: the node's map; over the bus: the same scans, for the picture
  src.truth.configure_grid(a.planner.resolution, safety, map);  // all unknown: the UAV knows nothing
  // The UAV cannot know yet, but the simulator does: endpoints in or next to
  // an obstacle are bad input.
  if (src.truth.clearance(start.x(), start.y(), 5.0) < safety.robot_radius)
    throw host::InputError("--start is closer than robot radius + margin to an obstacle");
  if (src.truth.clearance(goal.x(), goal.y(), 5.0) < safety.robot_radius)
    throw host::InputError("--goal is closer than robot radius + margin to an obstacle");
  const bool on_bus = !a.bus.empty();
  if (setup.external && (on_bus || a.node_args))
    throw host::InputError("--planner " + std::string(a.planner.planner.c_str()) +
                     ": an OMPL peer plans in dqp-sim's process only (dqp-node is built without OMPL)");
  if (!on_bus && !a.node_args && (a.bus_drop > 0 || a.bus_corrupt > 0 || !a.bus_flood.empty()))
    throw host::InputError("--bus-drop, --bus-corrupt and --bus-flood act on a bus: they need --bus IFACE");
  if ((on_bus || a.node_args) && a.plan_latency > 0)
    throw host::InputError("--plan-latency: over the bus dqp-node plans in real time; it is for in-process flights");
  double unplug_at = -1.0, unplug_for = 0.0;
  if (!a.unplug.empty()) {
    const Vec3 u = host::parse_point(a.unplug, "--unplug");
    require(u.x() >= 0 && u.y() > 0, "--unplug T,D: T >= 0 and D > 0 seconds");
    unplug_at = u.x();
    unplug_for = u.y();
  }
  if (a.node_args) {
    // The node covers the same area as this flight's planning grid.
    const GridGeometry& g = map.geometry();
    std::vector<std::string> args = host::option_args(a.planner, a.flight);
    std::ostringstream area;
    area.precision(15);
    area << g.origin.x() << "," << g.origin.y() << "," << g.origin.x() + g.nx * g.resolution << ","
         << g.origin.y() + g.ny * g.resolution;
    args.insert(args.begin(), {"--area", area.str()});
    for (std::size_t i = 0; i < args.size(); ++i) std::printf("%s%s", i ? " " : "", args[i].c_str());
    std::printf("\n");
    return 0;
  }
  check_outputs({{"--report", a.report_json}, {"--trace", a.trace_csv}, {"--svg", a.svg}}, {a.world});

  // The vehicle side: quadrotor, controller, wind, LIDAR over the truth.
  Quadrotor quad;
  quad.hover_at(Eigen::Vector3d(start.x(), start.y(), a.flight.flight_height));
  ControllerGains gains;
  gains.max_speed = a.flight.speed;  // --speed is a limit the vehicle keeps, not only the setpoints' speed
  Controller controller(gains);
  Wind wind(a.wind, a.planner.seed);
  TruthCaster caster(src.truth);
  QuadPose pose(quad);
  const LidarParams lp = lidar_params(a, src.truth);
  SimulatedLidar lidar(lp, caster, pose);
  auto scan = std::make_unique<Scan>();

  // The node side: in-process, the node loop itself; over the bus, a port.
  hal::SteadyClock clock;
  CpuTimedExecutor inline_plans;
  NodeLoop node;
  InProcessLink link;
  hal::SocketCanPort port;
  std::unique_ptr<BusVehicle> bus;
  const protocol::MissionCommand go_to{1, protocol::CommandAction::kGoto, 0, 1, goal};
  const protocol::MissionCommand go{1, protocol::CommandAction::kStart, 0, 0, Vec3::Zero()};
  if (on_bus) {
    char why[256];
    if (!port.open(a.bus.c_str(), why, sizeof why)) throw host::InputError(std::string("--bus: ") + why);
    BusFaults faults;
    faults.drop = a.bus_drop;
    faults.corrupt = a.bus_corrupt;
    faults.seed = a.planner.seed;
    if (!a.bus_flood.empty()) {
      const Vec3 f = host::parse_point(a.bus_flood, "--bus-flood");
      if (!(f.x() >= 0 && f.y() > 0 && f.y() <= 60)) throw host::InputError("--bus-flood T,D: T >= 0 and 0 < D <= 60 seconds");
      faults.flood_at = f.x();
      faults.flood_for = f.y();
    }
    bus = std::make_unique<BusVehicle>(port, faults);
    if (!a.quiet) std::fprintf(stderr, "dqp-sim fly: waiting for dqp-node's heartbeat on %s\n", a.bus.c_str());
    if (!bus->wait_for_node(a.node_wait_s)) {
      char msg[160];
      std::snprintf(msg, sizeof msg, "--bus %s: no heartbeat from dqp-node within %g s (is it running on this bus?)",
                    a.bus.c_str(), a.node_wait_s);
      throw host::InputError(msg);
    }
    bus->setpoint_at = bus->heartbeat_at = 0.0;  // the node's 500 ms start now
  } else {
    NodeParams np = make_node_params(setup, a.flight, a.planner.seed);
    np.mission.plan_latency_s = a.plan_latency;
    node.configure(*node_storage, setup.planner(), setup.set->refiner, inline_plans, &clock, np);
    link.command(go_to);
    link.command(go);
  }

  std::vector<PlanRecord> plans;
  int plans_seen = 0;
  // In-process: every plan's output is there to keep. Over the bus: what the
  // status message says of the newest one.
  auto collect_plans = [&](double t, const Vec3& where) {
    if (on_bus) {
      while (plans_seen < bus->status.plans) {
        PlanRecord rec;
        ++plans_seen;
        rec.event.t_s = t;
        rec.event.from = where;
        if (plans_seen == bus->status.plans) {
          rec.event.plan_ms = bus->status.last_plan_ms;
          rec.episodes = bus->status.last_episodes;
          rec.event.ok = (bus->status.faults & protocol::kFaultPlanFailed) == 0;
        }
        plans.push_back(std::move(rec));
      }
      return;
    }
    const Mission& mission = node.mission();
    if (!node.mission_started()) return;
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
  };

  std::ofstream trace;
  if (!a.trace_csv.empty()) {
    trace.open(a.trace_csv);
    if (!trace) throw host::InputError(a.trace_csv + ": cannot write file");
    trace << "t,x,y,z,vx,vy,vz,yaw\n" << std::fixed << std::setprecision(4);
  }
  const bool tty = !a.quiet && ::isatty(STDERR_FILENO);
  const double dt = 1.0 / kPhysicsHz;
  const int control_every = static_cast<int>(kPhysicsHz / kControlHz);
  double t = 0.0, flown = 0.0, peak_speed = 0.0, min_clearance = 1e9, next_progress = 0.0, next_command = 0.0;
  int collisions = 0, vehicle_holds = 0;
  bool vehicle_holding = false, node_took_mission = false;
  double behind_s = 0.0;  // how far the simulation fell behind the wall clock (bus mode)
  Setpoint sp;
  sp.position = quad.state().p;
  Vec3 hold_point = quad.state().p;
  std::vector<Vec3> flown_path{quad.state().p}, setpoint_trail;
  std::string end_reason;
  const auto wall0 = std::chrono::steady_clock::now();
  // Collisions are judged at every physics step (a graze between control ticks
  // counts); this cap only needs to exceed the robot radius.
  const double touch_cap = setup.safety.robot_radius + 0.1;
  auto mode = [&]() { return on_bus ? bus->status.mode : node.mode(); };
  auto mission_over = [&]() {
    const protocol::NodeMode m = mode();
    return node_took_mission && (m == protocol::NodeMode::kReached || m == protocol::NodeMode::kFailed);
  };
  for (long step = 0; !mission_over(); ++step) {
    if (t >= a.max_time) {
      end_reason = "timeout after " + std::to_string(static_cast<int>(a.max_time)) + " s of simulated time";
      break;
    }
    if (step % control_every == 0) {
      const QuadState& s = quad.state();
      const bool unplugged = t >= unplug_at && t < unplug_at + unplug_for;
      const protocol::VehicleState vs{t, s.p, s.v, std::remainder(s.yaw(), 2.0 * M_PI)};
      if (on_bus) {
        if (!unplugged) bus->send_state(vs);
        if (!unplugged && lidar.poll(t, *scan)) {
          bus->send_scan(*scan);
          integrate_scan(map, *scan);  // the picture's map: the same scans the node got
        }
        // The mission goes out until the node's status shows it taken, and
        // again whenever a node shows up without it (one that restarted).
        const bool node_has_mission =
            bus->statuses > 0 && bus->status.command_seq == go.seq && bus->status.mode != protocol::NodeMode::kIdle;
        if (!node_has_mission && t >= next_command) {
          bus->send_command(go_to);
          bus->send_command(go);
          next_command = t + 0.5;
        }
        bus->pump(t);
        if (bus->statuses > 0 && bus->status.command_seq == go.seq && bus->status.mode != protocol::NodeMode::kIdle)
          node_took_mission = true;
        // The vehicle's own failsafe: no setpoint or heartbeat for 500 ms -> hold.
        const bool node_silent = t - bus->setpoint_at > 0.5 || t - bus->heartbeat_at > 0.5;
        if (node_silent && !vehicle_holding) {
          vehicle_holding = true;
          if (bus->setpoints > 0) ++vehicle_holds;  // before the first setpoint it simply hovers
          hold_point = s.p;
        }
        if (!node_silent) vehicle_holding = false;
        if (vehicle_holding) {
          sp = Setpoint{};
          sp.position = hold_point;
          sp.yaw = s.yaw();
        } else if (bus->setpoints > 0) {
          sp.position = bus->setpoint.position;
          sp.velocity = bus->setpoint.velocity;
          sp.yaw = bus->setpoint.yaw;
        }
      } else {
        link.tick(t, unplugged ? nullptr : &vs, unplugged ? nullptr : &lidar);
        if (setup.external) {
          node.step(t, link);  // an OMPL peer allocates per plan: outside the heap budget
        } else {
          const hal::HeapWatchScope node_takes_no_heap;  // the heap budget counts what the node loop allocates: 0
          node.step(t, link);
        }
        node_took_mission = node.mission_started();
        sp.position = link.setpoint.position;
        sp.velocity = link.setpoint.velocity;
        sp.yaw = link.setpoint.yaw;
      }
      collect_plans(t, s.p);
      if (step % (control_every * 5) == 0) setpoint_trail.push_back(sp.position);
      if (trace) trace << t << "," << s.p.x() << "," << s.p.y() << "," << s.p.z() << "," << s.v.x() << "," << s.v.y() << ","
                       << s.v.z() << "," << s.yaw() << "\n";
      min_clearance = std::min(min_clearance, src.truth.clearance(s.p.x(), s.p.y(), 10.0));
      peak_speed = std::max(peak_speed, s.v.head<2>().norm());
      flown += (s.p - flown_path.back()).head<2>().norm();
      flown_path.push_back(s.p);
      if (!a.quiet && t >= next_progress) {
        const double dist = (goal - s.p).head<2>().norm();
        std::fprintf(stderr, "%st=%6.1f s  pos=(%6.2f, %6.2f)  to goal %6.2f m  plans %3d  %s%s", tty ? "\r" : "", t,
                     s.p.x(), s.p.y(), dist, static_cast<int>(plans.size()), protocol::to_string(mode()),
                     tty ? "   " : "\n");
        next_progress = t + (tty ? 0.5 : 10.0);
      }
    }
    const Eigen::Vector4d cmd = controller.command(quad.state(), quad.params(), sp);
    quad.step(dt, cmd, wind.force(t, dt));
    t += dt;
    if (on_bus) {
      // Real time: the node runs on the wall clock.
      const auto due = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t));
      const auto now = std::chrono::steady_clock::now();
      if (now < due) std::this_thread::sleep_until(due);
      else behind_s = std::max(behind_s, std::chrono::duration<double>(now - due).count());
      bus->flood(t);
      bus->pump(t);
    }
    // A real vehicle that touches an obstacle has crashed: the mission ends there.
    const Eigen::Vector3d& p = quad.state().p;
    const double near = src.truth.clearance(p.x(), p.y(), touch_cap);
    if (near < setup.safety.robot_radius || src.truth.blocked(p.x(), p.y())) {
      collisions = 1;
      min_clearance = std::min(min_clearance, near);
      flown += (p - flown_path.back()).head<2>().norm();
      flown_path.push_back(p);
      char why[160];
      std::snprintf(why, sizeof why, "collision at t = %.2f s, (%.2f, %.2f): %.2f m from an obstacle (robot radius %.2f m)", t,
                    p.x(), p.y(), near, setup.safety.robot_radius);
      end_reason = why;
      break;
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const bool reached = node_took_mission && mode() == protocol::NodeMode::kReached;
  if (end_reason.empty() && mode() == protocol::NodeMode::kFailed)
    end_reason = on_bus ? "dqp-node reports the mission failed (mode failed; its own report says why)" : node.failure_reason();
  if (!on_bus && node.mission_started() && node.mission().plans() == 1 && node.mission().last_plan_event().status == Status::kGoalInvalid)
    throw host::InputError("--goal is inside an obstacle or within the robot radius of one");

  // Plan statistics: exact in-process; over the bus, from the status messages.
  double plan_min = 0, plan_mean = 0, plan_max = 0;
  if (on_bus) {
    std::vector<double> ms;
    for (const auto& p : plans)
      if (p.event.plan_ms > 0) ms.push_back(p.event.plan_ms);
    if (!ms.empty()) {
      plan_min = *std::min_element(ms.begin(), ms.end());
      plan_max = *std::max_element(ms.begin(), ms.end());
      plan_mean = std::accumulate(ms.begin(), ms.end(), 0.0) / ms.size();
    }
  } else if (node.mission_started()) {
    plan_min = node.mission().plan_ms_min();
    plan_mean = node.mission().plan_ms_mean();
    plan_max = node.mission().plan_ms_max();
  }
  const int replans = std::max(0, static_cast<int>(plans.size()) - 1);

  report = nlohmann::json::object();
  report["world"] = a.world;
  report["planner"] = a.planner.planner.c_str();
  report["seed"] = a.planner.seed;
  report["resolution"] = a.planner.resolution;
  report["reached_goal"] = reached;
  report["success"] = reached && collisions == 0;
  report["end_reason"] = end_reason;
  report["collisions"] = collisions;
  report["min_clearance_m"] = min_clearance;
  report["flown_length_m"] = flown;
  report["peak_speed_mps"] = peak_speed;  // horizontal, sampled at the control rate
  report["mission_time_s"] = t;
  report["wall_time_s"] = wall_s;
  report["replans"] = replans;
  report["static_bytes"] = plan_static_bytes(setup.planner());
  report["charge_plan_time"] = a.flight.charge_plan_time;
  report["plan_latency_s"] = a.plan_latency;
  report["plan_ms"] = {{"mean", plan_mean}, {"min", plan_min}, {"max", plan_max}};
  if (!on_bus && inline_plans.jobs > 0)
    report["plan_cpu_ms"] = {{"total", inline_plans.cpu_ms},
                             {"per_plan", inline_plans.cpu_ms / inline_plans.jobs},
                             {"jobs", inline_plans.jobs}};  // a retried plan's attempts are one job
  report["node"] = on_bus ? "dqp-node over CAN bus " + a.bus : std::string("in-process");
  if (on_bus) {
    nlohmann::json b = bus->statistics(std::max(t, 1e-3));
    b["interface"] = a.bus;
    b["vehicle_holds"] = vehicle_holds;  // times setpoints or heartbeat stopped for 500 ms
    b["simulation_behind_wall_clock_max_s"] = behind_s;
    b["node_status"] = {{"rejected_frames", bus->status.rejected_frames},
                        {"dropped_scans", bus->status.dropped_scans},
                        {"deadline_overruns", bus->status.deadline_overruns},
                        {"plans", bus->status.plans},
                        {"scans", bus->status.scans}};
    if (!a.bus_log_note.empty()) b["log"] = a.bus_log_note;
    report["bus"] = b;
  } else {
    report["new_obstacle_cells"] = node.mission_started() ? node.mission().new_obstacle_cells() : 0;
    report["failsafe_holds"] = node.failsafe_entries();
  }
  nlohmann::json plan_list = nlohmann::json::array();
  for (const auto& p : plans) {
    nlohmann::json entry = {{"t_s", p.event.t_s}, {"plan_ms", p.event.plan_ms}, {"episodes", p.episodes},
                            {"window", p.window}, {"ok", p.event.ok}, {"status", to_string(p.event.status)}};
    if (nlohmann::json terms = complexity_terms_json(p.complexity); !terms.is_null())
      entry["complexity_terms"] = std::move(terms);
    plan_list.push_back(std::move(entry));
  }
  report["plans"] = plan_list;
  if (trace.is_open()) finish_output(trace, a.trace_csv);
  if (!a.report_json.empty()) write_json(a.report_json, report);

  if (!a.svg.empty()) {
    MissionPicture pic;
    pic.truth = &src.truth;
    pic.x0 = src.truth.origin_x();
    pic.y0 = src.truth.origin_y();
    pic.width = src.truth.size_x();
    pic.height = src.truth.size_y();
    pic.map = &map;
    pic.plans = &plans;
    pic.setpoint_trail = &setpoint_trail;
    pic.flown_path = &flown_path;
    pic.start = start;
    pic.goal = goal;
    pic.collision = collisions > 0;
    pic.over_bus = on_bus;
    pic.mission_s = t;
    char caption[320];
    std::snprintf(caption, sizeof caption, "%s  %s  %s  flown %.2f m in %.1f s  replans %d  min clearance %.2f m%s",
                  a.world.c_str(), a.planner.planner.c_str(), reached ? "goal reached" : "FAILED", flown, t, replans,
                  min_clearance, on_bus ? ("  (dqp-node over " + a.bus + ")").c_str() : "");
    pic.caption = caption;
    draw_mission(pic, a.svg);
  }

  if (print) {
    std::printf("%s: %s, flown %.2f m in %.1f s (wall %.2f s), %d replans, plan %.1f/%.1f/%.1f ms (min/mean/max), "
                "min clearance %.2f m, %d collisions\n",
                a.world.c_str(), reached ? "goal reached" : "mission failed", flown, t, wall_s, replans, plan_min, plan_mean,
                plan_max, min_clearance, collisions);
    if (on_bus) {
      const nlohmann::json& b = report["bus"];
      std::printf("bus %s: load %.1f %% of 1/5 Mbit/s CAN FD, largest setpoint gap %.1f ms, %ld setpoints, vehicle holds %d, "
                  "node rejected %u frames, dropped %u scans, %u deadline overruns\n",
                  a.bus.c_str(), b["bus_load_percent"].get<double>(), b["largest_setpoint_gap_ms"].get<double>(),
                  bus->setpoints, vehicle_holds, bus->status.rejected_frames, bus->status.dropped_scans,
                  static_cast<unsigned>(bus->status.deadline_overruns));
    }
  }
  if (reached && collisions == 0) return 0;
  if (print)
    std::fprintf(stderr, "dqp-sim fly: mission failed: %s%s\n", end_reason.c_str(),
                 collisions == 0 ? grid_hint(src, setup, safety, a.planner.resolution, start, goal).c_str() : "");
  return 1;
}

namespace {

// The numeric vehicle and sensor options, listed once: registered on fly and
// bench, and named in bench's summary when a run changes them.
struct VehicleOption {
  const char* name;
  double FlyArgs::*field;
  const char* help;
  Range range;
};
constexpr VehicleOption kVehicleOptions[] = {
    {"max-time", &FlyArgs::max_time, "give up after this much simulated time, s", Range::above(0, 3600)},
    {"wind", &FlyArgs::wind,
     "mean force of wind gusts on the 1.5 kg quadrotor, N (0: calm; 1 N pushes it at 0.67 m/s^2, 3 N is a strong gust)",
     Range::closed(0, 50)},
    {"lidar-range", &FlyArgs::lidar_range, "LIDAR range, m", Range::above(0, 1000)},
    // The LIDAR is polled once per control tick, on the node loop's 50 Hz grid.
    {"lidar-rate", &FlyArgs::lidar_rate, "LIDAR sweeps per second", Range::above(0, kControlHz)},
    {"lidar-noise", &FlyArgs::lidar_noise, "LIDAR range noise (sigma), m", Range::closed(0, 1)},
    {"lidar-dropout", &FlyArgs::lidar_dropout, "probability a beam returns nothing", Range::below(0, 1)},
    {"plan-latency", &FlyArgs::plan_latency,
     "a new plan takes effect this many simulated seconds after it started, on top of --charge-plan-time "
     "(in-process only: the same flight every run, as a slower planner would fly it)",
     Range::closed(0, 10)},
};
// fly's options for a flight over the bus (bench runs in-process only).
constexpr VehicleOption kBusOptions[] = {
    {"node-wait", &FlyArgs::node_wait_s, "--bus: seconds to wait for dqp-node's heartbeat", Range::above(0, 600)},
    {"bus-drop", &FlyArgs::bus_drop, "--bus: lose this share of the frames at random, both ways (fault test)",
     Range::closed(0, 0.5)},
    {"bus-corrupt", &FlyArgs::bus_corrupt,
     "--bus: damage this share of the vehicle's frames: a flipped payload or CRC bit, a wrong length, an unknown id "
     "(fault test)",
     Range::closed(0, 0.5)},
};
constexpr Range kBeamsRange = Range::closed(1, Scan::kMaxBeams);

}  // namespace

void check_vehicle_options(const FlyArgs& a) {
  char why[160];
  for (const auto& table : {std::span<const VehicleOption>(kVehicleOptions), std::span<const VehicleOption>(kBusOptions)})
    for (const VehicleOption& o : table)
      if (!o.range.contains(a.*o.field)) {
        (void)refuse_out_of_range((std::string("--") + o.name).c_str(), a.*o.field, o.range, false, why, sizeof why);
        throw host::InputError(why);
      }
  if (!kBeamsRange.contains(a.beams)) {
    (void)refuse_out_of_range("--beams", a.beams, kBeamsRange, true, why, sizeof why);
    throw host::InputError(why);
  }
}

void add_vehicle_options(CLI::App& cmd, FlyArgs& a) {
  for (const VehicleOption& o : kVehicleOptions)
    cmd.add_option(std::string("--") + o.name, a.*o.field, o.help)->capture_default_str()->check(host::in_range(o.range));
  cmd.add_option("--beams", a.beams, "LIDAR beams per sweep")->capture_default_str()->check(host::in_range(kBeamsRange, true));
  cmd.add_option("--sensor", a.sensor,
                 "lidar: the LIDAR above; paper: the paper framework's sensor, every obstacle in line of sight with no "
                 "range limit (2048 beams to the world's far corner, no noise)")
      ->capture_default_str()
      ->check(CLI::IsMember({"lidar", "paper"}));
  host::add_flight_options(cmd, a.flight);
}

std::string vehicle_options_changed(const FlyArgs& a) {
  const FlyArgs defaults;
  std::string out;
  char buf[64];
  for (const VehicleOption& o : kVehicleOptions) {
    if (a.*o.field == defaults.*o.field) continue;
    std::snprintf(buf, sizeof buf, " %s=%g", o.name, a.*o.field);
    out += buf;
  }
  if (a.beams != defaults.beams) out += " beams=" + std::to_string(a.beams);
  if (a.sensor != defaults.sensor) out += " sensor=" + a.sensor;
  out += host::flight_options_changed(a.flight);
  return out;
}

void register_fly(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<FlyArgs>();
  args->planner.resolution = 0.5;
  CLI::App* cmd = app.add_subcommand("fly", "fly a mission in an unknown world: map with the LIDAR, replan, reach the goal");
  cmd->footer(kClearanceAndDeterminismHelp);
  cmd->add_option("--world", args->world, "indoor, outdoor, or a map file (*.yaml, *.map, *.json)")->capture_default_str();
  cmd->add_option("--start", args->start, "start X,Y in m (default: the world's)");
  cmd->add_option("--goal", args->goal, "goal X,Y in m (default: the world's)");
  add_sim_planner_options(*cmd, args->planner);
  add_vehicle_options(*cmd, *args);
  cmd->add_flag("--quiet", args->quiet, "no progress line");
  cmd->add_option("--report", args->report_json, "write the mission report (JSON)");
  cmd->add_option("--trace", args->trace_csv, "write the flight trace (CSV t,x,y,z,vx,vy,vz,yaw; 50 rows/s)");
  cmd->add_option("--svg", args->svg, "write a picture of the mission (SVG)");
  cmd->add_option("--bus", args->bus,
                  "fly against a separate dqp-node over this SocketCAN interface (CAN FD, e.g. vcan0), in real time");
  cmd->add_flag("--node-args", args->node_args, "print the dqp-node options that match this flight, and exit");
  for (const VehicleOption& o : kBusOptions)
    cmd->add_option(std::string("--") + o.name, (*args).*o.field, o.help)->capture_default_str()->check(host::in_range(o.range));
  cmd->add_option("--bus-log", args->bus_log_note, "--bus: where the bus log of this run is (recorded in the report)");
  cmd->add_option("--unplug", args->unplug, "T,D: the vehicle sends no state and no scans from T s for D s (failsafe test)");
  cmd->add_option("--bus-flood", args->bus_flood, "--bus: T,D: unknown frames at the bus's full rate from T s for D s (fault test)");
  cmd->callback([args, &exit_code]() {
    nlohmann::json report;
    exit_code = run_fly(*args, report, true);
  });
}

}  // namespace dqp::sim
