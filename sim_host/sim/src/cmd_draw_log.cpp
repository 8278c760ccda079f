// dqp-sim draw-log: the picture of a mission from its bus log, the same
// drawing as `fly`: where the vehicle flew (VEHICLE_STATE), what its LIDAR
// found (the scans, reassembled and mapped as the node does), the goal, the
// node's setpoints and each plan's time (from PLANNER_STATUS). With
// --replayed, setpoints and plans are those of `dqp-replay`.
#include <CLI/CLI.hpp>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <dqp/sim/commands.hpp>
#include <dqp/sim/outputs.hpp>
#include <dqp/host/candump.hpp>
#include <dqp/protocol/messages.hpp>
#include <dqp/protocol/scan_transfer.hpp>
#include <dqp/map/scan.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/sim/mission_picture.hpp>
#include <dqp/sim/world.hpp>

namespace dqp::sim {

namespace {

using namespace dqp::protocol;

std::vector<CanFrame> read_log(const std::string& path) {
  std::vector<CanFrame> frames;
  long unparsed = 0;
  std::string why;
  if (!host::read_candump_file(path, frames, unparsed, why)) throw host::InputError(why);
  return frames;
}

constexpr Range kResolutionRange = Range::closed(0.05, 5);

struct DrawArgs {
  std::string log, replayed, svg, world;
  double resolution = 0.25;
};

int draw_log(const DrawArgs& a) {
  if (a.svg.empty()) throw host::InputError("--svg FILE is required");
  check_outputs({{"--svg", a.svg}}, {a.log, a.replayed, a.world});
  if (!kResolutionRange.contains(a.resolution)) {
    char why[120];
    (void)refuse_out_of_range("--resolution", a.resolution, kResolutionRange, false, why, sizeof why);
    throw host::InputError(why);
  }
  const std::vector<CanFrame> bus = read_log(a.log);
  const std::vector<CanFrame> node = a.replayed.empty() ? bus : read_log(a.replayed);

  std::vector<Vec3> flown;
  std::vector<std::pair<std::int64_t, Vec3>> at;  // where the vehicle was, by receive time
  Vec3 goal = Vec3::Zero();
  bool have_goal = false;
  auto scans = std::make_unique<ScanAssembler>();
  std::vector<std::unique_ptr<Scan>> taken;
  double lo_x = 1e18, lo_y = 1e18, hi_x = -1e18, hi_y = -1e18;
  for (const CanFrame& f : bus) {
    VehicleState s;
    MissionCommand c;
    if (f.id == kVehicleStateId && decode(f, s) == Status::kOk) {
      if (flown.empty() || (s.position - flown.back()).head<2>().norm() > 0.02) flown.push_back(s.position);
      at.emplace_back(f.timestamp_us, s.position);
    } else if (f.id == kMissionCommandId && decode(f, c) == Status::kOk && c.action == CommandAction::kGoto) {
      goal = c.point;
      have_goal = true;
    } else if ((f.id == kScanMetaId || f.id == kScanDataId) && scans->accept(f) == ScanAssembler::Result::kComplete) {
      taken.push_back(std::make_unique<Scan>(scans->scan()));
      const Scan& sc = *taken.back();
      lo_x = std::min(lo_x, sc.origin.x() - sc.range_max);
      lo_y = std::min(lo_y, sc.origin.y() - sc.range_max);
      hi_x = std::max(hi_x, sc.origin.x() + sc.range_max);
      hi_y = std::max(hi_y, sc.origin.y() + sc.range_max);
    }
  }
  if (flown.empty()) throw host::InputError(a.log + ": no VEHICLE_STATE frames: not a dqp bus log");
  MissionPicture pic;
  std::optional<MapSource> src;
  if (!a.world.empty()) {
    src = load_map_source(a.world);
    pic.truth = &src->truth;
    lo_x = src->truth.origin_x();
    lo_y = src->truth.origin_y();
    hi_x = lo_x + src->truth.size_x();
    hi_y = lo_y + src->truth.size_y();
  } else if (taken.empty()) {
    lo_x = hi_x = flown.front().x();
    lo_y = hi_y = flown.front().y();
    for (const Vec3& p : flown) {
      lo_x = std::min(lo_x, p.x() - 5);
      hi_x = std::max(hi_x, p.x() + 5);
      lo_y = std::min(lo_y, p.y() - 5);
      hi_y = std::max(hi_y, p.y() + 5);
    }
  }
  // The map of what the scans showed, coarser when the area is large.
  GridGeometry g;
  g.resolution = a.resolution;
  while (std::ceil((hi_x - lo_x) / g.resolution) * std::ceil((hi_y - lo_y) / g.resolution) > static_cast<double>(kMaxCells))
    g.resolution *= 2;
  g.nx = static_cast<int>(std::ceil((hi_x - lo_x) / g.resolution));
  g.ny = static_cast<int>(std::ceil((hi_y - lo_y) / g.resolution));
  g.origin = Vec3(lo_x, lo_y, 0);
  auto map = std::make_unique<GridMap>();
  if (map->configure(g, SafetyParams{}) != Status::kOk) throw host::InputError("the log's area does not make a map");
  map->fill(CellState::kUnknown);
  for (const auto& sc : taken) integrate_scan(*map, *sc);

  // Setpoints and plans: the node's (recorded, or replayed).
  std::vector<Vec3> trail;
  std::vector<PlanRecord> plans;
  int plans_seen = 0, setpoints = 0;
  std::size_t k = 0;
  double first_s = -1, last_s = 0;
  for (const CanFrame& f : node) {
    SetpointMsg sp;
    PlannerStatus st;
    if (f.id == kSetpointId && decode(f, sp) == Status::kOk) {
      if (setpoints++ % 5 == 0) trail.push_back(sp.position);
      if (first_s < 0) first_s = sp.time_s;
      last_s = sp.time_s;
    } else if (f.id == kPlannerStatusId && decode(f, st) == Status::kOk && st.plans > plans_seen) {
      while (k + 1 < at.size() && at[k + 1].first <= f.timestamp_us) ++k;
      for (; plans_seen < st.plans; ++plans_seen) {
        PlanRecord r;
        r.event.t_s = first_s < 0 ? 0 : last_s - first_s;
        r.event.from = at.empty() ? Vec3::Zero() : at[k].second;
        r.event.plan_ms = st.last_plan_ms;
        r.event.ok = (st.faults & kFaultPlanFailed) == 0;
        plans.push_back(r);
      }
    }
  }
  double flown_m = 0;
  for (std::size_t i = 1; i < flown.size(); ++i) flown_m += (flown[i] - flown[i - 1]).head<2>().norm();
  pic.x0 = lo_x;
  pic.y0 = lo_y;
  pic.width = hi_x - lo_x;
  pic.height = hi_y - lo_y;
  pic.map = map.get();
  pic.plans = &plans;
  pic.setpoint_trail = &trail;
  pic.flown_path = &flown;
  pic.start = flown.front();
  pic.goal = have_goal ? goal : flown.back();
  pic.over_bus = true;
  pic.mission_s = std::max(0.0, last_s - first_s);
  pic.setpoint_label = a.replayed.empty() ? "(re)plan points; dashed: the node's setpoints"
                                          : "(re)plan points; dashed: the replayed node's setpoints";
  char caption[512];
  std::snprintf(caption, sizeof caption, "%s%s: flown %.2f m, %zu scans, %d plans, %d setpoints", a.log.c_str(),
                a.replayed.empty() ? "" : " (replayed)", flown_m, taken.size(), plans_seen, setpoints);
  pic.caption = caption;
  draw_mission(pic, a.svg);
  std::printf("%s: flown %.2f m, %zu scans, %d plans, %d setpoints -> %s\n", a.log.c_str(), flown_m, taken.size(),
              plans_seen, setpoints, a.svg.c_str());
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
