// dqp-sim draw-log: the picture of a mission from its bus log, the same
// drawing as `fly`: where the vehicle flew (VEHICLE_STATE), what its LIDAR
// found (the scans, reassembled and mapped as the node does), the goal, the
// node's setpoints and each plan's time (from PLANNER_STATUS). With
// --replayed, setpoints and plans are those of `dqp-replay`.
#include <CLI/CLI.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <dqp/sim/commands.hpp>
#include <dqp/sim/outputs.hpp>
#include <dqp/host/candump.hpp>
#include <dqp/protocol/dispatch.hpp>
#include <dqp/protocol/messages.hpp>
#include <dqp/protocol/scan_transfer.hpp>
#include <dqp/map/scan.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/sim/mission_picture.hpp>
#include <dqp/sim/world.hpp>

namespace dqp::sim {

namespace {

using namespace dqp::protocol;

std::vector<CanFrame> read_log(const std::string& path) { return host::read_candump_file(path).frames; }

constexpr Range kResolutionRange = Range::closed(0.05, 5);

struct DrawArgs {
  std::string log, replayed, svg, world;
  double resolution = 0.25;
};

// What the vehicle's side of the log shows: where it flew, the goal it was
// sent to, and the scans, reassembled as the node does.
struct VehicleSide {
  std::vector<Vec3> flown;
  std::vector<std::pair<std::int64_t, Vec3>> at;  // where the vehicle was, by receive time
  std::optional<Vec3> goal;
  std::unique_ptr<ScanAssembler> scans = std::make_unique<ScanAssembler>();
  std::vector<std::unique_ptr<Scan>> taken;
  std::int64_t frame_us = 0;  // the receive time of the frame being read

  void on(const VehicleState& s) {
    if (flown.empty() || (s.position - flown.back()).head<2>().norm() > 0.02) flown.push_back(s.position);
    at.emplace_back(frame_us, s.position);
  }
  void on(const MissionCommand& c) {
    if (c.action == CommandAction::kGoto) goal = c.point;
  }
  void on_scan_frame(const CanFrame& f) {
    if (scans->accept(f) == ScanAssembler::Result::kComplete) taken.push_back(std::make_unique<Scan>(scans->scan()));
  }
};

// What the node's side shows: its setpoints and, from its status, its plans.
struct NodeSide {
  explicit NodeSide(const VehicleSide& v) : vehicle(v) {}
  const VehicleSide& vehicle;
  std::vector<Vec3> trail;
  std::vector<PlanRecord> plans;
  int plans_seen = 0, setpoints = 0;
  std::size_t k = 0;  // the vehicle's last position at or before this frame
  double first_s = -1, last_s = 0;
  std::int64_t frame_us = 0;

  void on(const SetpointMsg& sp) {
    if (setpoints++ % 5 == 0) trail.push_back(sp.position);
    if (first_s < 0) first_s = sp.time_s;
    last_s = sp.time_s;
  }
  void on(const PlannerStatus& st) {
    if (st.plans <= plans_seen) return;
    const auto& at = vehicle.at;
    while (k + 1 < at.size() && at[k + 1].first <= frame_us) ++k;
    add_plans_from_status(st, first_s < 0 ? 0 : last_s - first_s, at.empty() ? Vec3::Zero() : at[k].second,
                          plans_seen, plans);
  }
};

template <class Side>
void read_side(const std::vector<CanFrame>& frames, Side& side) {
  for (const CanFrame& f : frames) {
    side.frame_us = f.timestamp_us;
    (void)dispatch(f, side);  // a frame that does not decode shows nothing
  }
}

struct Area {
  double lo_x = 1e18, lo_y = 1e18, hi_x = -1e18, hi_y = -1e18;
};

// The world drawn: the truth's, else where the scans reached, else 5 m
// around the flown path.
Area picture_area(const VehicleSide& v, const MapSource* truth) {
  if (truth != nullptr) {
    const TruthMap& t = truth->truth;
    return {t.origin_x(), t.origin_y(), t.origin_x() + t.size_x(), t.origin_y() + t.size_y()};
  }
  Area r;
  for (const auto& sc : v.taken) {
    r.lo_x = std::min(r.lo_x, sc->origin.x() - sc->range_max);
    r.lo_y = std::min(r.lo_y, sc->origin.y() - sc->range_max);
    r.hi_x = std::max(r.hi_x, sc->origin.x() + sc->range_max);
    r.hi_y = std::max(r.hi_y, sc->origin.y() + sc->range_max);
  }
  if (!v.taken.empty()) return r;
  r.lo_x = r.hi_x = v.flown.front().x();
  r.lo_y = r.hi_y = v.flown.front().y();
  for (const Vec3& p : v.flown) {
    r.lo_x = std::min(r.lo_x, p.x() - 5);
    r.hi_x = std::max(r.hi_x, p.x() + 5);
    r.lo_y = std::min(r.lo_y, p.y() - 5);
    r.hi_y = std::max(r.hi_y, p.y() + 5);
  }
  return r;
}

// The map of what the scans showed, coarser when the area is large.
std::unique_ptr<GridMap> scan_map(const VehicleSide& v, const Area& area, double resolution) {
  GridGeometry g;
  g.resolution = resolution;
  const double w = area.hi_x - area.lo_x, h = area.hi_y - area.lo_y;
  while (std::ceil(w / g.resolution) * std::ceil(h / g.resolution) > static_cast<double>(kMaxCells)) g.resolution *= 2;
  g.nx = static_cast<int>(std::ceil(w / g.resolution));
  g.ny = static_cast<int>(std::ceil(h / g.resolution));
  g.origin = Vec3(area.lo_x, area.lo_y, 0);
  auto map = std::make_unique<GridMap>();
  if (map->configure(g, SafetyParams{}) != Status::kOk) throw host::InputError("the log's area does not make a map");
  map->fill(CellState::kUnknown);
  for (const auto& sc : v.taken) integrate_scan(*map, *sc);
  return map;
}

int draw_log(const DrawArgs& a) {
  if (a.svg.empty()) throw host::InputError("--svg FILE is required");
  host::check_output_files({{"--svg", a.svg}}, {a.log, a.replayed, a.world});
  if (!kResolutionRange.contains(a.resolution)) {
    char why[120];
    (void)refuse_out_of_range("--resolution", a.resolution, kResolutionRange, false, why, sizeof why);
    throw host::InputError(why);
  }
  const std::vector<CanFrame> bus = read_log(a.log);
  VehicleSide vehicle;
  read_side(bus, vehicle);
  if (vehicle.flown.empty()) throw host::InputError(a.log + ": no VEHICLE_STATE frames: not a dqp bus log");
  std::optional<MapSource> src;
  if (!a.world.empty()) src = load_map_source(a.world);
  const Area area = picture_area(vehicle, src ? &*src : nullptr);
  const std::unique_ptr<GridMap> map = scan_map(vehicle, area, a.resolution);
  NodeSide node(vehicle);
  read_side(a.replayed.empty() ? bus : read_log(a.replayed), node);  // the node's setpoints and plans: recorded, or replayed

  const std::vector<Vec3>& flown = vehicle.flown;
  double flown_m = 0;
  for (std::size_t i = 1; i < flown.size(); ++i) flown_m += (flown[i] - flown[i - 1]).head<2>().norm();
  MissionPicture pic;
  pic.truth = src ? &src->truth : nullptr;
  pic.x0 = area.lo_x;
  pic.y0 = area.lo_y;
  pic.width = area.hi_x - area.lo_x;
  pic.height = area.hi_y - area.lo_y;
  pic.map = map.get();
  pic.plans = &node.plans;
  pic.setpoint_trail = &node.trail;
  pic.flown_path = &flown;
  pic.start = flown.front();
  pic.goal = vehicle.goal.value_or(flown.back());
  pic.over_bus = true;
  pic.mission_s = std::max(0.0, node.last_s - node.first_s);
  pic.setpoint_label = a.replayed.empty() ? "(re)plan points; dashed: the node's setpoints"
                                          : "(re)plan points; dashed: the replayed node's setpoints";
  char caption[512];
  std::snprintf(caption, sizeof caption, "%s%s: flown %.2f m, %zu scans, %d plans, %d setpoints", a.log.c_str(),
                a.replayed.empty() ? "" : " (replayed)", flown_m, vehicle.taken.size(), node.plans_seen, node.setpoints);
  pic.caption = caption;
  draw_mission(pic, a.svg);
  std::printf("%s: flown %.2f m, %zu scans, %d plans, %d setpoints -> %s\n", a.log.c_str(), flown_m,
              vehicle.taken.size(), node.plans_seen, node.setpoints, a.svg.c_str());
  return 0;
}

}  // namespace

void register_draw_log(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<DrawArgs>();
  CLI::App* cmd = app.add_subcommand("draw-log", "the picture of a mission from its bus log (candump -L), as fly draws it");
  cmd->add_option("--log", args->log, "the bus log: vehicle state, scans, commands (and the node's frames)")->required();
  cmd->add_option("--replayed", args->replayed, "the frames dqp-node --replay wrote (--replay-out): draw its setpoints and plans");
  cmd->add_option("--svg", args->svg, "write the picture here (SVG)")->required();
  cmd->add_option("--world", args->world, "draw the truth of this world too (indoor, outdoor, a map file)");
  cmd->add_option("--resolution", args->resolution, "cell size of the map drawn from the scans, m")
      ->capture_default_str()
      ->check(host::in_range(kResolutionRange));
  cmd->callback([args, &exit_code]() { exit_code = draw_log(*args); });
}

}  // namespace dqp::sim
