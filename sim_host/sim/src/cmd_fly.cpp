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
#include <tuple>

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
#include <dqp/hal/key_file.hpp>
#include <dqp/hal/socketcan_port.hpp>
#include <dqp/node/node_loop.hpp>
#include <dqp/protocol/scan_transfer.hpp>
#include <dqp/sim/lidar.hpp>
#include <dqp/sim/map_io.hpp>
#include <dqp/sim/moving_world.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/sim/mission_picture.hpp>
#include <dqp/sim/outputs.hpp>
#include <dqp/sim/sim_planners.hpp>
#include <dqp/sim/node_end.hpp>
#include <dqp/sim/quadrotor.hpp>

namespace dqp::sim {

namespace {

constexpr double kPhysicsHz = 400.0;   // RK4 step
constexpr double kControlHz = 50.0;    // mission update and trace rows

class QuadPose final : public PoseSource {
 public:
  explicit QuadPose(const Quadrotor& q) : quad_(q) {}
  Vec3 position() const override { return quad_.state().p; }
  double yaw() const override { return quad_.state().yaw(); }

 private:
  const Quadrotor& quad_;
};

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

// How far --movers keep their walks from the start and the goal: a mover
// that meets the UAV hovering there tests nothing but the count.
constexpr double kMoversKeepClear = 2.0;

// What a flight is flown with, checked before anything runs.
struct Flight {
  MapSource src;
  Vec3 start, goal;
  host::PlannerSetup setup;
  SafetyParams safety;  // the planner's: the robot radius plus --margin
  std::vector<Mover> movers;  // the world's, then --movers
  double unplug_at = -1.0, unplug_for = 0.0;
  bool on_bus = false;
  std::size_t static_bytes = 0;  // the planner's, the map's and the output's storage
};

// Throws host::InputError on anything the flight cannot be flown with.
void check_flight(const FlyArgs& a, Flight& f) {
  f.src = load_map_source(a.world);
  resolve_endpoints(f.src, a.start, a.goal, f.start, f.goal);
  host::check_flight_options(a.flight);
  check_vehicle_options(a);
  configure_sim_planners(a.planner, f.setup);
  f.static_bytes = plan_static_bytes(f.setup.planner());
  // The planner keeps `margin` beyond the robot radius: room for tracking error.
  // Collisions are judged against the truth with the robot radius alone.
  f.safety = planning_safety(f.setup, a.flight);
  if (a.sensor == "lidar" && a.lidar_range <= f.safety.robot_radius) {
    char why[160];
    std::snprintf(why, sizeof why, "--lidar-range must exceed robot radius + margin (%.2f m): obstacles would be seen only inside it",
                  f.safety.robot_radius);
    throw host::InputError(why);
  }
  // The UAV cannot know yet, but the simulator does: endpoints in or next to
  // an obstacle are bad input.
  if (f.src.truth.clearance(f.start.x(), f.start.y(), 5.0) < f.safety.robot_radius)
    throw host::InputError("--start is closer than robot radius + margin to an obstacle");
  if (f.src.truth.clearance(f.goal.x(), f.goal.y(), 5.0) < f.safety.robot_radius)
    throw host::InputError("--goal is closer than robot radius + margin to an obstacle");
  f.movers = f.src.movers;
  if (a.movers > 0) {
    const std::vector<Mover> more = random_movers(f.src.truth, a.movers, a.mover_speed, a.planner.seed, f.start.head<2>(),
                                                  f.goal.head<2>(), kMoversKeepClear);
    f.movers.insert(f.movers.end(), more.begin(), more.end());
  }
  f.on_bus = !a.bus.empty();
  if (f.setup.external && (f.on_bus || a.node_args))
    throw host::InputError("--planner " + std::string(a.planner.planner.c_str()) +
                     ": an OMPL peer plans in dqp-sim's process only (dqp-node is built without OMPL)");
  if (!f.on_bus && !a.node_args &&
      (a.bus_drop > 0 || a.bus_corrupt > 0 || !a.bus_flood.empty() || a.bus_attack >= 0 || a.state_delay_ms > 0))
    throw host::InputError("--bus-drop, --bus-corrupt, --bus-flood, --bus-attack and --state-delay-ms act on a bus: they need --bus IFACE");
  if (!f.on_bus && !a.node_args && !a.rplidar_pty.empty())
    throw host::InputError("--rplidar-pty: the device is for a dqp-node over the bus: it needs --bus IFACE");
  if (f.on_bus && a.key.empty() && !a.insecure)
    throw host::InputError("--bus: no --key: the vehicle obeys only the holder of the bus key (dqp-can keygen writes one); "
                           "--insecure flies without");
  if (!a.key.empty() && a.insecure) throw host::InputError("--key and --insecure: give one");
  if (f.on_bus && a.bus_attack >= 0 && a.key.empty()) throw host::InputError("--bus-attack: the rogue sender is refused by a key: needs --key");
  if ((f.on_bus || a.node_args) && a.plan_latency > 0)
    throw host::InputError("--plan-latency: over the bus dqp-node plans in real time; it is for in-process flights");
  if (!a.unplug.empty()) {
    const Vec3 u = host::parse_point(a.unplug, "--unplug");
    if (!(u.x() >= 0 && u.y() > 0)) throw host::InputError("--unplug T,D: T >= 0 and D > 0 seconds");
    f.unplug_at = u.x();
    f.unplug_for = u.y();
  }
}

// --node-args: the dqp-node options of this flight, covering the same area
// as its planning grid.
void print_node_args(const FlyArgs& a, const GridMap& map) {
  const GridGeometry& g = map.geometry();
  std::vector<std::string> args = host::option_args(a.planner, a.flight);
  std::ostringstream area;
  area.precision(15);
  area << g.origin.x() << "," << g.origin.y() << "," << g.origin.x() + g.nx * g.resolution << ","
       << g.origin.y() + g.ny * g.resolution;
  args.insert(args.begin(), {"--area", area.str()});
  for (std::size_t i = 0; i < args.size(); ++i) std::printf("%s%s", i ? " " : "", args[i].c_str());
  std::printf("\n");
}

// The far corner of the map from `goal`: where a rogue's go-to would send the vehicle.
Vec3 far_corner(const GridMap& map, const Vec3& goal) {
  const GridGeometry& g = map.geometry();
  const double x0 = g.origin.x(), y0 = g.origin.y(), x1 = x0 + g.nx * g.resolution, y1 = y0 + g.ny * g.resolution;
  return Vec3(std::abs(goal.x() - x0) > std::abs(goal.x() - x1) ? x0 + 0.5 : x1 - 0.5,
              std::abs(goal.y() - y0) > std::abs(goal.y() - y1) ? y0 + 0.5 : y1 - 0.5, goal.z());
}

BusNodeOptions bus_options(const FlyArgs& a, const GridMap& map, const Vec3& goal) {
  BusNodeOptions o;
  if (!a.key.empty()) {
    protocol::BusKey key;
    char why[400];
    if (!hal::read_key_file(a.key.c_str(), "--key", key, why, sizeof why)) throw host::InputError(why);
    o.auth.key = key;
  }
  o.auth.clock_skew_s = a.clock_skew_ms * 1e-3;
  o.faults.attack_at = a.bus_attack;
  o.faults.attack_goal = far_corner(map, goal);
  o.interface = a.bus;
  o.node_wait_s = a.node_wait_s;
  o.quiet = a.quiet;
  o.log_note = a.bus_log_note;
  o.rplidar_pty = a.rplidar_pty;
  o.faults.drop = a.bus_drop;
  o.faults.state_delay_s = a.state_delay_ms * 1e-3;
  o.faults.corrupt = a.bus_corrupt;
  o.faults.seed = a.planner.seed;
  if (!a.bus_flood.empty()) {
    const Vec3 flood = host::parse_point(a.bus_flood, "--bus-flood");
    if (!(flood.x() >= 0 && flood.y() > 0 && flood.y() <= 60))
      throw host::InputError("--bus-flood T,D: T >= 0 and 0 < D <= 60 seconds");
    o.faults.flood_at = flood.x();
    o.faults.flood_for = flood.y();
  }
  return o;
}

// The vehicle side: quadrotor, controller, wind, LIDAR over the truth.
struct SimVehicle {
  SimVehicle(const FlyArgs& a, const Flight& f)
      : controller(gains(a)), wind(a.wind, a.planner.seed), caster(f.src.truth, f.movers), pose(quad),
        lidar(lidar_params(a, f.src.truth), caster, pose) {
    quad.hover_at(Eigen::Vector3d(f.start.x(), f.start.y(), a.flight.flight_height));
  }
  static ControllerGains gains(const FlyArgs& a) {
    ControllerGains g;
    g.max_speed = a.flight.speed;  // --speed is a limit the vehicle keeps, not only the setpoints' speed
    return g;
  }
  Quadrotor quad;
  Controller controller;
  Wind wind;
  WorldCaster caster;
  QuadPose pose;
  SimulatedLidar lidar;
};

// What a flight did: the track the report, the picture and the summary show.
struct Track {
  double t = 0.0, flown = 0.0, peak_speed = 0.0, min_clearance = 1e9, wall_s = 0.0;
  int collisions = 0;  // with the static world: each ends the flight
  MoverContacts mover_contacts;
  bool reached = false;
  std::vector<Vec3> flown_path, setpoint_trail;
  std::vector<Vec3> reflex_points;  // where the vehicle was when the reflex began to brake
  std::uint32_t reflex_seen = 0;
  std::vector<PlanRecord> plans;
  PlanTimes times;  // of `plans`, once the mission is over
  std::string end_reason;

  void fly_to(const Vec3& p) {
    flown += (p - flown_path.back()).head<2>().norm();
    flown_path.push_back(p);
  }
};

// The bookkeeping of one control tick: trace row, clearance, speed, length,
// progress line.
void record_tick(const FlyArgs& a, const Flight& f, const NodeEnd& node, const QuadState& s, bool tty,
                 std::ofstream& trace, double& next_progress, Track& track) {
  const double t = track.t;
  if (trace) trace << t << "," << s.p.x() << "," << s.p.y() << "," << s.p.z() << "," << s.v.x() << "," << s.v.y() << ","
                   << s.v.z() << "," << s.yaw() << "\n";
  track.min_clearance = std::min(track.min_clearance, f.src.truth.clearance(s.p.x(), s.p.y(), 10.0));
  track.peak_speed = std::max(track.peak_speed, s.v.head<2>().norm());
  track.fly_to(s.p);
  if (a.quiet || t < next_progress) return;
  const double dist = (f.goal - s.p).head<2>().norm();
  std::fprintf(stderr, "%st=%6.1f s  pos=(%6.2f, %6.2f)  to goal %6.2f m  plans %3d  %s%s", tty ? "\r" : "", t,
               s.p.x(), s.p.y(), dist, static_cast<int>(track.plans.size()), protocol::to_string(node.mode()),
               tty ? "   " : "\n");
  next_progress = t + (tty ? 0.5 : 10.0);
}

// A real vehicle that touches an obstacle has crashed: true, with the
// collision in `track`, when it does at the end of this physics step.
// Collisions are judged at every physics step (a graze between control ticks
// counts); the clearance cap only needs to exceed the robot radius.
bool crashed(const Flight& f, const Eigen::Vector3d& p, Track& track) {
  const double radius = f.setup.safety.robot_radius;
  const double near = f.src.truth.clearance(p.x(), p.y(), radius + 0.1);
  if (near >= radius && !f.src.truth.blocked(p.x(), p.y())) return false;
  track.collisions = 1;
  track.min_clearance = std::min(track.min_clearance, near);
  track.fly_to(p);
  char why[160];
  std::snprintf(why, sizeof why, "collision at t = %.2f s, (%.2f, %.2f): %.2f m from an obstacle (robot radius %.2f m)",
                track.t, p.x(), p.y(), near, radius);
  track.end_reason = why;
  return true;
}

// Flies until the node reports the mission reached or failed, the vehicle
// crashes or --max-time runs out.
void fly_mission(const FlyArgs& a, const Flight& f, SimVehicle& v, NodeEnd& node, std::ofstream& trace, Track& track) {
  const bool tty = !a.quiet && ::isatty(STDERR_FILENO);
  const double dt = 1.0 / kPhysicsHz;
  const int control_every = static_cast<int>(kPhysicsHz / kControlHz);
  double next_progress = 0.0;
  Setpoint sp;
  sp.position = v.quad.state().p;
  track.flown_path = {v.quad.state().p};
  const auto wall0 = std::chrono::steady_clock::now();
  auto mission_over = [&]() {
    const protocol::NodeMode m = node.mode();
    return node.took_mission() && (m == protocol::NodeMode::kReached || m == protocol::NodeMode::kFailed);
  };
  for (long step = 0; !mission_over(); ++step) {
    if (track.t >= a.max_time) {
      track.end_reason = "timeout after " + std::to_string(static_cast<int>(a.max_time)) + " s of simulated time";
      break;
    }
    if (step % control_every == 0) {
      const QuadState& s = v.quad.state();
      node.control(track.t, s, track.t >= f.unplug_at && track.t < f.unplug_at + f.unplug_for, sp);
      node.collect_plans(track.t, s.p, track.plans);
      for (; track.reflex_seen < node.reflex_brakes(); ++track.reflex_seen) track.reflex_points.push_back(s.p);
      if (step % (control_every * 5) == 0) track.setpoint_trail.push_back(sp.position);
      record_tick(a, f, node, s, tty, trace, next_progress, track);
    }
    const Eigen::Vector4d cmd = v.controller.command(v.quad.state(), v.quad.params(), sp);
    v.quad.step(dt, cmd, v.wind.force(track.t, dt));
    track.t += dt;
    node.after_step(track.t);
    if (crashed(f, v.quad.state().p, track)) break;
    if (!f.movers.empty())
      track.mover_contacts.check(f.movers, track.t, v.quad.state().p, v.quad.state().v, f.setup.safety.robot_radius);
  }
  if (tty) std::fprintf(stderr, "\n");
  track.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  track.reached = node.took_mission() && node.mode() == protocol::NodeMode::kReached;
  track.times = node.plan_times(track.plans);
  if (track.end_reason.empty() && node.mode() == protocol::NodeMode::kFailed) track.end_reason = node.failure();
  if (track.end_reason.empty() && track.mover_contacts.uav_fault() > 0) {
    const MoverContact& c = *std::find_if(track.mover_contacts.list().begin(), track.mover_contacts.list().end(),
                                          [](const MoverContact& k) { return k.uav_fault; });
    char why[200];
    std::snprintf(why, sizeof why, "the UAV ran into %s %d at t = %.2f s, (%.2f, %.2f), at %.2f m/s toward it",
                  c.kind.c_str(), c.mover, c.t_s, c.where.x(), c.where.y(), c.closing_mps);
    track.end_reason = why;
  }
}

// The goal reached with no collision of the UAV's doing.
bool succeeded(const Track& track) {
  return track.reached && track.collisions == 0 && track.mover_contacts.uav_fault() == 0;
}

nlohmann::json fly_report(const FlyArgs& a, const Flight& f, const Track& track, const NodeEnd& node) {
  const PlanTimes& times = track.times;
  nlohmann::json report = nlohmann::json::object();
  report["world"] = a.world;
  report["planner"] = a.planner.planner.c_str();
  report["seed"] = a.planner.seed;
  report["resolution"] = a.planner.resolution;
  report["reached_goal"] = track.reached;
  report["success"] = succeeded(track);
  report["end_reason"] = track.end_reason;
  report["collisions"] = track.collisions;
  report["movers"] = f.movers.size();
  report["mover_collisions"] = track.mover_contacts.to_json();
  report["min_clearance_m"] = track.min_clearance;
  report["flown_length_m"] = track.flown;
  report["peak_speed_mps"] = track.peak_speed;  // horizontal, sampled at the control rate
  report["mission_time_s"] = track.t;
  report["wall_time_s"] = track.wall_s;
  report["replans"] = std::max(0, static_cast<int>(track.plans.size()) - 1);
  report["static_bytes"] = f.static_bytes;
  report["charge_plan_time"] = a.flight.charge_plan_time;
  report["plan_latency_s"] = a.plan_latency;
  report["plan_ms"] = {{"mean", times.mean_ms}, {"min", times.min_ms}, {"max", times.max_ms}};
  node.report(track.t, report);
  nlohmann::json plan_list = nlohmann::json::array();
  for (const auto& p : track.plans) {
    nlohmann::json entry = {{"t_s", p.event.t_s}, {"plan_ms", p.event.plan_ms}, {"episodes", p.episodes},
                            {"window", p.window}, {"ok", p.event.ok}, {"status", to_string(p.event.status)}};
    if (nlohmann::json terms = complexity_terms_json(p.complexity); !terms.is_null())
      entry["complexity_terms"] = std::move(terms);
    plan_list.push_back(std::move(entry));
  }
  report["plans"] = plan_list;
  return report;
}

RunResult fly_result(const Flight& f, const Track& track) {
  const PlanTimes& times = track.times;
  RunResult r;
  r.exit_code = succeeded(track) ? 0 : 1;
  r.planned = true;
  r.mission_s = track.t;
  r.mover_collisions_uav = track.mover_contacts.uav_fault();
  r.mover_collisions_mover = track.mover_contacts.mover_fault();
  r.length_m = track.flown;
  r.min_clearance_m = track.min_clearance;
  r.collisions = track.collisions;
  r.replans = std::max(0, static_cast<int>(track.plans.size()) - 1);
  r.plan_ms_mean = times.mean_ms;
  r.plan_ms_max = times.max_ms;
  for (const auto& p : track.plans) r.plans.push_back({p.event.plan_ms, p.episodes});
  r.plan_jobs = times.cpu_jobs;
  if (times.cpu_jobs > 0) r.cpu_ms_per_plan = times.cpu_ms / times.cpu_jobs;
  r.static_bytes = static_cast<double>(f.static_bytes);
  return r;
}

void draw_flight(const FlyArgs& a, const Flight& f, const GridMap& map, const Track& track) {
  MissionPicture pic;
  pic.truth = &f.src.truth;
  pic.x0 = f.src.truth.origin_x();
  pic.y0 = f.src.truth.origin_y();
  pic.width = f.src.truth.size_x();
  pic.height = f.src.truth.size_y();
  pic.map = &map;
  pic.plans = &track.plans;
  pic.setpoint_trail = &track.setpoint_trail;
  pic.flown_path = &track.flown_path;
  pic.movers = &f.movers;
  pic.reflex_points = &track.reflex_points;
  pic.start = f.start;
  pic.goal = f.goal;
  pic.collision = track.collisions > 0;
  pic.over_bus = f.on_bus;
  pic.mission_s = track.t;
  char caption[320];
  std::snprintf(caption, sizeof caption, "%s  %s  %s  flown %.2f m in %.1f s  replans %d  min clearance %.2f m%s",
                a.world.c_str(), a.planner.planner.c_str(), track.reached ? "goal reached" : "FAILED", track.flown,
                track.t, std::max(0, static_cast<int>(track.plans.size()) - 1), track.min_clearance,
                f.on_bus ? ("  (dqp-node over " + a.bus + ")").c_str() : "");
  pic.caption = caption;
  draw_mission(pic, a.svg);
}

void print_summary(const FlyArgs& a, const Track& track, const NodeEnd& node) {
  const PlanTimes& times = track.times;
  std::printf("%s: %s, flown %.2f m in %.1f s (wall %.2f s), %d replans, plan %.1f/%.1f/%.1f ms (min/mean/max), "
              "min clearance %.2f m, %d collisions\n",
              a.world.c_str(), track.reached ? "goal reached" : "mission failed", track.flown, track.t, track.wall_s,
              std::max(0, static_cast<int>(track.plans.size()) - 1), times.min_ms, times.mean_ms, times.max_ms,
              track.min_clearance, track.collisions);
  if (!track.mover_contacts.list().empty())
    std::printf("contacts with movers: %d of the UAV's doing, %d a mover's\n", track.mover_contacts.uav_fault(),
                track.mover_contacts.mover_fault());
  std::fputs(node.summary(track.t).c_str(), stdout);
}

std::unique_ptr<NodeEnd> make_node_end(const FlyArgs& a, Flight& f, NodeStorage& storage, SimVehicle& v) {
  if (f.on_bus) return std::make_unique<BusNode>(bus_options(a, storage.map, f.goal), v.lidar, v.caster, storage.map, f.goal);
  NodeParams np = make_node_params(f.setup, a.flight, a.planner.seed);
  np.mission.plan_latency_s = a.plan_latency;
  return std::make_unique<InProcessNode>(storage, f.setup, np, v.lidar, f.goal);
}

}  // namespace

int run_fly(const FlyArgs& a, nlohmann::json& report, RunResult& result, bool print) {
  Flight f;
  check_flight(a, f);
  // In-process the node's map; over the bus the same scans, for the picture.
  auto node_storage = std::make_unique<NodeStorage>();
  f.src.truth.configure_grid(a.planner.resolution, f.safety, node_storage->map);  // all unknown: the UAV knows nothing
  if (a.node_args) {
    print_node_args(a, node_storage->map);
    return 0;
  }
  if (!a.truth_map.empty()) {
    host::check_output_files({{"--truth-map", a.truth_map}}, {a.world});
    write_ros_map(f.src.truth, a.truth_map);
    return 0;
  }
  host::check_output_files({{"--report", a.report_json}, {"--trace", a.trace_csv}, {"--svg", a.svg}}, {a.world});
  SimVehicle vehicle(a, f);
  const std::unique_ptr<NodeEnd> node = make_node_end(a, f, *node_storage, vehicle);
  std::ofstream trace;
  if (!a.trace_csv.empty()) {
    trace.open(a.trace_csv);
    if (!trace) throw host::InputError(a.trace_csv + ": cannot write file");
    trace << "t,x,y,z,vx,vy,vz,yaw\n" << std::fixed << std::setprecision(4);
  }
  Track track;
  fly_mission(a, f, vehicle, *node, trace, track);
  if (node->goal_refused())
    throw host::InputError("--goal is inside an obstacle or within the robot radius of one");
  report = fly_report(a, f, track, *node);
  const TruthMap::ObstacleAgreement agreement = f.src.truth.obstacle_agreement(node_storage->map);
  report["map_obstacle_cells"] = {{"at_the_end", agreement.obstacle_cells}, {"free_in_truth", agreement.free_in_truth}};
  result = fly_result(f, track);
  if (trace.is_open()) finish_output(trace, a.trace_csv);
  if (!a.report_json.empty()) write_json(a.report_json, report);
  if (!a.svg.empty()) draw_flight(a, f, node_storage->map, track);
  if (print) print_summary(a, track, *node);
  if (result.exit_code == 0) return 0;
  if (print)
    std::fprintf(stderr, "dqp-sim fly: mission failed: %s%s\n", track.end_reason.c_str(),
                 track.collisions == 0 ? grid_hint(f.src, f.setup, f.safety, a.planner.resolution, f.start, f.goal).c_str() : "");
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
    {"mover-speed", &FlyArgs::mover_speed, "speed of the --movers, m/s", Range::above(0, 50)},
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
    {"state-delay-ms", &FlyArgs::state_delay_ms,
     "--bus: send each vehicle state this long after it was measured, ms (a slow flight-controller link; latency test)",
     Range::closed(0, 2000)},
    {"bus-corrupt", &FlyArgs::bus_corrupt,
     "--bus: damage this share of the vehicle's frames: a flipped payload or CRC bit, a wrong length, an unknown id "
     "(fault test)",
     Range::closed(0, 0.5)},
};
constexpr Range kBeamsRange = Range::closed(1, Scan::kMaxBeams);
constexpr Range kMoversRange = Range::closed(0, 200);

}  // namespace

void check_vehicle_options(const FlyArgs& a) {
  char why[160];
  for (const auto& table : {std::span<const VehicleOption>(kVehicleOptions), std::span<const VehicleOption>(kBusOptions)})
    for (const VehicleOption& o : table)
      if (!o.range.contains(a.*o.field)) {
        (void)refuse_out_of_range((std::string("--") + o.name).c_str(), a.*o.field, o.range, false, why, sizeof why);
        throw host::InputError(why);
      }
  for (const auto& [name, value, range] : {std::tuple{"--beams", a.beams, kBeamsRange}, {"--movers", a.movers, kMoversRange}})
    if (!range.contains(value)) {
      (void)refuse_out_of_range(name, value, range, true, why, sizeof why);
      throw host::InputError(why);
    }
}

void add_vehicle_options(CLI::App& cmd, FlyArgs& a) {
  for (const VehicleOption& o : kVehicleOptions)
    cmd.add_option(std::string("--") + o.name, a.*o.field, o.help)->capture_default_str()->check(host::in_range(o.range));
  cmd.add_option("--beams", a.beams, "LIDAR beams per sweep")->capture_default_str()->check(host::in_range(kBeamsRange, true));
  cmd.add_option("--movers", a.movers,
                 "add this many moving obstacles (0.3 m discs walking back and forth, placed by --seed, kept 2 m from "
                 "start and goal) to the world's own")
      ->capture_default_str()
      ->check(host::in_range(kMoversRange, true));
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
  if (a.movers != defaults.movers) out += " movers=" + std::to_string(a.movers);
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
  cmd->add_option("--truth-map", args->truth_map,
                  "write the world's truth (its static obstacles) as a ROS map, this YAML and a PGM beside it, and exit: "
                  "the world dqp-node --lidar sim: ray-casts");
  cmd->add_option("--rplidar-pty", args->rplidar_pty,
                  "--bus: play the LIDAR as an RPLIDAR A-series on a pseudo-terminal, linked at this path, for a dqp-node "
                  "reading it (--lidar rplidar:PATH): its standard scan at --lidar-rate with --beams samples a turn, each "
                  "ray-cast where and when it is measured; no scans go on the bus");
  cmd->add_option("--unplug", args->unplug, "T,D: the vehicle sends no state and no scans from T s for D s (failsafe test)");
  cmd->add_option("--bus-flood", args->bus_flood, "--bus: T,D: unknown frames at the bus's full rate from T s for D s (fault test)");
  cmd->add_option("--key", args->key, "--bus: the bus key file (dqp-can keygen; the node's): seal what the vehicle sends, obey "
                  "only authentic, fresh setpoints and heartbeats");
  cmd->add_flag("--insecure", args->insecure, "--bus: no key: CRC-only frames, obeyed from anyone on the bus");
  cmd->add_option("--clock-skew-ms", args->clock_skew_ms, "--bus --key: how far apart the vehicle's and the node's clocks may be")
      ->capture_default_str()->check(host::in_range(Range::closed(1, 60000)));
  cmd->add_option("--bus-attack", args->bus_attack,
                  "--bus --key: T: a rogue sender from T s: forged go-to, state and scan, a second of forged states at the "
                  "bus's full rate, then a replayed start and land (attack test)")->check(host::in_range(Range::closed(0, 1e6)));
  cmd->callback([args, &exit_code]() {
    nlohmann::json report;
    RunResult result;
    exit_code = run_fly(*args, report, result, true);
  });
}

}  // namespace dqp::sim
