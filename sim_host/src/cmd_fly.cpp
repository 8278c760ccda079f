// dqp-sim fly: the online mission in simulated time. The UAV starts knowing
// nothing; the simulated LIDAR (hal/) maps the world as it flies; the core's
// Mission replans when the remaining trajectory collides; a quadrotor model
// with a cascaded controller flies the setpoints.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>

#include "cli_common.hpp"
#include "commands.hpp"
#include "dqp/hal/clock.hpp"
#include "dqp/hal/sim_lidar.hpp"
#include "error.hpp"
#include "outputs.hpp"
#include "quadrotor.hpp"

namespace dqp::sim {

namespace {

constexpr double kPhysicsHz = 400.0;   // RK4 step
constexpr double kControlHz = 50.0;    // mission update and trace rows

class TruthCaster final : public hal::RayCaster {
 public:
  explicit TruthCaster(const TruthMap& t) : truth_(t) {}
  double cast(double x, double y, double angle, double max_range) const override {
    return truth_.raycast(x, y, angle, max_range);
  }

 private:
  const TruthMap& truth_;
};

class QuadPose final : public hal::PoseSource {
 public:
  explicit QuadPose(const Quadrotor& q) : quad_(q) {}
  Vec3 position() const override { return quad_.state().p; }
  double yaw() const override { return quad_.state().yaw(); }

 private:
  const Quadrotor& quad_;
};

// What the picture and the report keep of each plan.
struct PlanRecord {
  PlanEvent event;
  int episodes = 0;
  int window = 0;
  std::vector<float> rewards;
  std::vector<Vec3> trajectory;
};

std::string colour(std::size_t i) {
  static const char* palette[] = {"#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#46a0b0", "#f032e6", "#9a6324", "#808000", "#000075"};
  return palette[i % 10];
}

void draw_rewards(Svg& svg, double left, double top, double w, double h, const std::vector<PlanRecord>& plans) {
  svg.rect(left, top, w, h, "#fafafa", "stroke=\"#999\"");
  std::size_t max_ep = 1;
  double hi = 0.1, lo = 0.0;
  for (const auto& p : plans) {
    max_ep = std::max(max_ep, p.rewards.size());
    for (float r : p.rewards) hi = std::max(hi, static_cast<double>(r));
  }
  lo = -0.25 * hi;  // collisions (-1 each) go off the bottom: the stable tail is what matters
  if (max_ep < 2) {
    svg.text(left + 20, top + h / 2, "no Q-learning plans in this mission (the planner has no episodes)", 13);
    return;
  }
  auto px = [&](double e) { return left + e / static_cast<double>(max_ep) * w; };
  auto py = [&](double r) { return top + h - (std::clamp(r, lo, hi) - lo) / (hi - lo) * h; };
  for (std::size_t i = 0; i < plans.size(); ++i) {
    const auto& rw = plans[i].rewards;
    if (rw.size() < 2) continue;
    std::ostringstream pts;
    const std::size_t stride = std::max<std::size_t>(1, rw.size() / 600);
    for (std::size_t e = 0; e < rw.size(); e += stride) pts << px(e) << "," << py(rw[e]) << " ";
    svg.raw("<polyline fill=\"none\" stroke=\"" + colour(i) + "\" stroke-width=\"1\" points=\"" + pts.str() + "\"/>");
  }
  svg.raw("<line x1=\"" + std::to_string(left) + "\" y1=\"" + std::to_string(py(0)) + "\" x2=\"" + std::to_string(left + w) +
          "\" y2=\"" + std::to_string(py(0)) + "\" stroke=\"#bbb\"/>");
  svg.text(left, top - 8, "episode reward of each Q plan (colour = trajectory on the left)", 13);
  svg.text(left, top + h + 16, "0", 11);
  svg.text(left + w - 40, top + h + 16, std::to_string(max_ep) + " ep.", 11);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f", hi);
  svg.text(left - 2, top + 10, buf, 11, "text-anchor=\"end\"");
}

}  // namespace

int run_fly(const FlyArgs& a, nlohmann::json& report, bool print) {
  const MapSource src = load_map_source(a.world);
  Vec3 start, goal;
  resolve_endpoints(src, a.start, a.goal, start, goal);
  auto require = [](bool ok, const std::string& why) {
    if (!ok) throw InputError(why);
  };
  require(a.speed > 0 && a.speed <= 10, "--speed must be in (0, 10] m/s");
  require(a.max_time > 0 && std::isfinite(a.max_time), "--max-time must be a positive number of seconds");
  require(a.margin >= 0 && std::isfinite(a.margin), "--margin must be >= 0 m");
  require(a.flight_height > 0 && a.flight_height <= 100, "--height must be in (0, 100] m");
  require(a.wind >= 0 && std::isfinite(a.wind), "--wind must be >= 0 N");
  require(a.beams >= 1 && a.beams <= Scan::kMaxBeams, "--beams must be 1.." + std::to_string(Scan::kMaxBeams));
  require(a.lidar_range > 0 && std::isfinite(a.lidar_range), "--lidar-range must be a positive number of metres");
  // The LIDAR is polled once per physics step: a faster rate would not be simulated.
  require(a.lidar_rate > 0 && a.lidar_rate <= kPhysicsHz, "--lidar-rate must be in (0, " + std::to_string(static_cast<int>(kPhysicsHz)) + "] Hz");
  require(a.lidar_noise >= 0 && a.lidar_noise <= 1, "--lidar-noise must be in [0, 1] m");
  require(a.lidar_dropout >= 0 && a.lidar_dropout < 1, "--lidar-dropout must be in [0, 1)");
  for (const std::string* out : {&a.report_json, &a.trace_csv, &a.svg}) check_writable(*out);
  PlannerSetup setup;
  configure_planners(a.planner, setup);
  // The planner keeps `margin` beyond the robot radius: room for tracking error.
  // Collisions are judged against the truth with the robot radius alone.
  SafetyParams planning_safety = setup.safety;
  planning_safety.robot_radius += a.margin;
  if (a.lidar_range <= planning_safety.robot_radius) {
    char why[160];
    std::snprintf(why, sizeof why, "--lidar-range must exceed robot radius + margin (%.2f m): obstacles would be seen only inside it",
                  planning_safety.robot_radius);
    throw InputError(why);
  }
  auto map = std::make_unique<GridMap>();
  src.truth.configure_grid(a.planner.resolution, planning_safety, *map);  // all unknown: the UAV knows nothing
  // The UAV cannot know yet, but the simulator does: endpoints in or next to
  // an obstacle are bad input.
  if (src.truth.clearance(start.x(), start.y(), 5.0) < planning_safety.robot_radius)
    throw InputError("--start is closer than robot radius + margin to an obstacle");
  if (src.truth.clearance(goal.x(), goal.y(), 5.0) < planning_safety.robot_radius)
    throw InputError("--goal is closer than robot radius + margin to an obstacle");

  Quadrotor quad;
  quad.hover_at(Eigen::Vector3d(start.x(), start.y(), a.flight_height));
  Controller controller;
  Wind wind(a.wind, a.planner.seed);
  TruthCaster caster(src.truth);
  QuadPose pose(quad);
  hal::LidarParams lp;
  lp.beams = a.beams;
  lp.range_max = a.lidar_range;
  lp.rate_hz = a.lidar_rate;
  lp.noise_sigma = a.lidar_noise;
  lp.dropout = a.lidar_dropout;
  lp.seed = a.planner.seed;
  hal::SimulatedLidar lidar(lp, caster, pose);
  hal::SteadyClock clock;
  auto scan = std::make_unique<Scan>();
  auto work = std::make_unique<PlanOutput>();
  auto mission = std::make_unique<Mission>();
  MissionParams mp;
  mp.cruise_speed = a.speed;
  mp.flight_height = a.flight_height;
  mp.charge_plan_time = a.charge_plan_time;
  mp.seed = a.planner.seed;

  std::vector<PlanRecord> plans;
  auto collect_plans = [&]() {
    while (static_cast<int>(plans.size()) < mission->plans()) {
      // Only the newest plan's output is still around; earlier failed attempts
      // of the same call show as events without a trajectory.
      PlanRecord rec;
      rec.event = mission->last_plan_event();
      const PlanReport& r = mission->last_plan().report;
      if (static_cast<int>(plans.size()) + 1 == mission->plans()) {
        rec.episodes = r.episodes;
        rec.window = r.window;
        rec.rewards.assign(r.rewards.begin(), r.rewards.end());
        if (rec.event.ok)
          for (const auto& s : mission->last_plan().trajectory) rec.trajectory.push_back(s.position);
      }
      plans.push_back(std::move(rec));
    }
  };

  lidar.poll(0.0, *scan);
  integrate_scan(*map, *scan);
  const Status first = mission->begin(*map, setup.planner(), setup.set->refiner, *work, setup.refine, start, goal, mp, &clock);
  collect_plans();
  if (first == Status::kGoalInvalid) throw InputError("--goal is inside an obstacle or within the robot radius of one");

  std::ofstream trace;
  if (!a.trace_csv.empty()) {
    trace.open(a.trace_csv);
    if (!trace) throw InputError(a.trace_csv + ": cannot write file");
    trace << "t,x,y,z,vx,vy,vz,yaw\n" << std::fixed << std::setprecision(4);
  }
  const bool tty = !a.quiet && ::isatty(STDERR_FILENO);
  const double dt = 1.0 / kPhysicsHz;
  const int control_every = static_cast<int>(kPhysicsHz / kControlHz);
  double t = 0.0, flown = 0.0, min_clearance = 1e9, next_progress = 0.0;
  int collisions = 0;
  Setpoint sp;
  sp.position = quad.state().p;
  std::vector<Vec3> flown_path{quad.state().p};
  std::string end_reason;
  const auto wall0 = std::chrono::steady_clock::now();
  // Collisions are judged at every physics step (a graze between control ticks
  // counts); this cap only needs to exceed the robot radius.
  const double touch_cap = setup.safety.robot_radius + 0.1;
  for (long step = 0; mission->state() == MissionState::kFlying; ++step) {
    if (t >= a.max_time) {
      end_reason = "timeout after " + std::to_string(static_cast<int>(a.max_time)) + " s of simulated time";
      break;
    }
    if (lidar.poll(t, *scan)) mission->on_scan(*scan);
    if (step % control_every == 0) {
      sp = mission->update(t, quad.state().p, quad.state().v);
      collect_plans();
      const QuadState& s = quad.state();
      if (trace) trace << t << "," << s.p.x() << "," << s.p.y() << "," << s.p.z() << "," << s.v.x() << "," << s.v.y() << ","
                       << s.v.z() << "," << s.yaw() << "\n";
      min_clearance = std::min(min_clearance, src.truth.clearance(s.p.x(), s.p.y(), 10.0));
      flown += (s.p - flown_path.back()).head<2>().norm();
      flown_path.push_back(s.p);
      if (!a.quiet && t >= next_progress) {
        const double dist = (goal - s.p).head<2>().norm();
        std::fprintf(stderr, "%st=%6.1f s  pos=(%6.2f, %6.2f)  to goal %6.2f m  replans %3d%s", tty ? "\r" : "", t, s.p.x(),
                     s.p.y(), dist, mission->replans(), tty ? "" : "\n");
        next_progress = t + (tty ? 0.5 : 10.0);
      }
    }
    const Eigen::Vector4d cmd = controller.command(quad.state(), quad.params(), sp);
    quad.step(dt, cmd, wind.force(t, dt));
    t += dt;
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
  const bool reached = mission->state() == MissionState::kReached;
  if (end_reason.empty() && mission->state() == MissionState::kFailed) end_reason = mission->failure_reason();

  report = nlohmann::json::object();
  report["world"] = a.world;
  report["planner"] = a.planner.planner;
  report["seed"] = a.planner.seed;
  report["resolution"] = a.planner.resolution;
  report["reached_goal"] = reached;
  report["success"] = reached && collisions == 0;
  report["end_reason"] = end_reason;
  report["collisions"] = collisions;
  report["min_clearance_m"] = min_clearance;
  report["flown_length_m"] = flown;
  report["mission_time_s"] = t;
  report["wall_time_s"] = wall_s;
  report["replans"] = mission->replans();
  report["new_obstacle_cells"] = mission->new_obstacle_cells();
  report["charge_plan_time"] = a.charge_plan_time;
  report["plan_ms"] = {{"mean", mission->plan_ms_mean()}, {"min", mission->plan_ms_min()}, {"max", mission->plan_ms_max()}};
  nlohmann::json plan_list = nlohmann::json::array();
  for (const auto& p : plans)
    plan_list.push_back({{"t_s", p.event.t_s}, {"plan_ms", p.event.plan_ms}, {"episodes", p.episodes}, {"window", p.window},
                         {"ok", p.event.ok}, {"status", to_string(p.event.status)}});
  report["plans"] = plan_list;
  if (!a.report_json.empty()) write_json(a.report_json, report);

  if (!a.svg.empty()) {
    const double scale = std::clamp(700.0 / std::max(src.truth.size_x(), src.truth.size_y()), 1.0, 40.0);
    const double map_w = src.truth.size_x() * scale, map_h = src.truth.size_y() * scale;
    Svg svg(map_w + 560, map_h + 90);
    const Svg::Frame f{10, 30, scale, src.truth.origin_x(), src.truth.origin_y(), src.truth.size_y()};
    svg.truth_layer(f, src.truth, "#c8c8c8");
    const GridGeometry& g = map->geometry();
    for (int i = 0; i < map->cell_count(); ++i) {
      if (map->state(i) != CellState::kOccupied) continue;
      const CellCoord c = map->coord(i);
      svg.world_rect(f, g.origin.x() + c.x * g.resolution, g.origin.y() + c.y * g.resolution, g.resolution, g.resolution, "#000");
    }
    for (std::size_t i = 0; i < plans.size(); ++i) svg.polyline(f, plans[i].trajectory, colour(i), 1.2, "stroke-opacity=\"0.8\"");
    svg.polyline(f, flown_path, "#1040ff", 2.5);
    for (const auto& p : plans) svg.circle(f, p.event.from, 4, "#ff9900", "stroke=\"#000\" stroke-width=\"0.5\"");
    svg.circle(f, start, 6, "#119944");
    svg.cross(f, goal, 7, "#d01010");
    if (collisions > 0) {
      const Vec3& crash = flown_path.back();
      svg.circle(f, crash, 9, "none", "stroke=\"#d01010\" stroke-width=\"2.5\"");
      svg.text(f.px(crash.x()) + 12, f.py(crash.y()) + 4, "collision", 13, "fill=\"#d01010\"");
    }
    char caption[256];
    std::snprintf(caption, sizeof caption, "%s  %s  %s  flown %.2f m in %.1f s  replans %d  min clearance %.2f m",
                  a.world.c_str(), a.planner.planner.c_str(), reached ? "goal reached" : "FAILED", flown, t,
                  mission->replans(), min_clearance);
    svg.text(10, 20, caption, 13);
    svg.legend(10, map_h + 50, {{"#c8c8c8", "truth (unknown to the UAV)"}, {"#000000", "obstacles the LIDAR found"}});
    svg.legend(230, map_h + 50, {{"#1040ff", "flown path"}, {"#ff9900", "(re)plan points, coloured lines: each plan"}});
    draw_rewards(svg, map_w + 60, 50, 470, map_h - 40, plans);
    svg.write(a.svg);
  }

  if (print) std::printf("%s: %s, flown %.2f m in %.1f s (wall %.2f s), %d replans, plan %.1f/%.1f/%.1f ms (min/mean/max), "
              "min clearance %.2f m, %d collisions\n",
              a.world.c_str(), reached ? "goal reached" : "mission failed", flown, t, wall_s, mission->replans(),
              mission->plan_ms_min(), mission->plan_ms_mean(), mission->plan_ms_max(), min_clearance, collisions);
  if (reached && collisions == 0) return 0;
  if (print) std::fprintf(stderr, "dqp-sim fly: mission failed: %s\n", end_reason.c_str());
  return 1;
}

namespace {

// The numeric vehicle and sensor options, listed once: registered on fly and
// bench, and named in bench's summary when a run changes them.
struct VehicleOption {
  const char* name;
  double FlyArgs::*field;
  const char* help;
};
constexpr VehicleOption kVehicleOptions[] = {
    {"max-time", &FlyArgs::max_time, "give up after this much simulated time, s"},
    {"speed", &FlyArgs::speed, "cruise speed, m/s"},
    {"height", &FlyArgs::flight_height, "flight height of 2D missions, m"},
    {"margin", &FlyArgs::margin, "planning clearance beyond the robot radius, m"},
    {"wind", &FlyArgs::wind, "mean wind gust force, N (0: calm)"},
    {"lidar-range", &FlyArgs::lidar_range, "LIDAR range, m"},
    {"lidar-rate", &FlyArgs::lidar_rate, "LIDAR sweeps per second"},
    {"lidar-noise", &FlyArgs::lidar_noise, "LIDAR range noise (sigma), m"},
    {"lidar-dropout", &FlyArgs::lidar_dropout, "probability a beam returns nothing"},
};

}  // namespace

void add_vehicle_options(CLI::App& cmd, FlyArgs& a) {
  for (const VehicleOption& o : kVehicleOptions)
    cmd.add_option(std::string("--") + o.name, a.*o.field, o.help)->capture_default_str();
  cmd.add_option("--beams", a.beams, "LIDAR beams per sweep")->capture_default_str();
  cmd.add_flag("--charge-plan-time", a.charge_plan_time,
               "the vehicle keeps flying the old trajectory while a replan runs (measured time)");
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
  if (a.charge_plan_time) out += " charge-plan-time";
  return out;
}

void register_fly(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<FlyArgs>();
  args->planner.resolution = 0.5;
  CLI::App* cmd = app.add_subcommand("fly", "fly a mission in an unknown world: map with the LIDAR, replan, reach the goal");
  cmd->add_option("--world", args->world, "indoor, outdoor, or a map file (*.yaml, *.map, *.json)")->capture_default_str();
  cmd->add_option("--start", args->start, "start X,Y in m (default: the world's)");
  cmd->add_option("--goal", args->goal, "goal X,Y in m (default: the world's)");
  add_planner_options(*cmd, args->planner);
  add_vehicle_options(*cmd, *args);
  cmd->add_flag("--quiet", args->quiet, "no progress line");
  cmd->add_option("--report", args->report_json, "write the mission report (JSON)");
  cmd->add_option("--trace", args->trace_csv, "write the flight trace (CSV t,x,y,z,vx,vy,vz,yaw; 50 rows/s)");
  cmd->add_option("--svg", args->svg, "write a picture of the mission (SVG)");
  cmd->callback([args, &exit_code]() {
    nlohmann::json report;
    exit_code = run_fly(*args, report, true);
  });
}

}  // namespace dqp::sim
