// libFuzzer target: LIDAR scans into the map, as a broken or hostile sensor
// sends them: NaN, infinite, negative and huge ranges, absurd beam counts,
// angles and origins, on maps of any shape and safety distance. Any crash,
// sanitizer report or inconsistent layer is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>

#include <dqp/map/grid_map.hpp>
#include <dqp/map/scan.hpp>
#include "fuzz_input.hpp"

namespace {

using namespace dqp;

void check_layers(const GridMap& map) {
  if (!map.layers_current()) fuzz::broken("fuzz_scan", "layers not current after a scan");
  int occupied = 0;
  for (int i = 0; i < map.cell_count(); ++i) {
    const float c = map.clearance(i);
    if (!(c >= 0.0f) || !std::isfinite(c)) fuzz::broken("fuzz_scan", "a clearance that is negative or not finite");
    const bool is_occupied = map.state(i) == CellState::kOccupied;
    occupied += is_occupied;
    // An occupied cell holds its obstacle (a marked sub-cell): its centre is at
    // most half the cell's diagonal from it; a cell not occupied holds none.
    bool any_mark = false;
    for (const GridMap::SubRow row : map.mask(i).rows) any_mark = any_mark || row != 0;
    if (is_occupied != any_mark) fuzz::broken("fuzz_scan", "a cell's obstacle mask disagrees with its state");
    if (is_occupied && c > 0.70711f * static_cast<float>(map.resolution()) * 1.0001f + 1e-6f)
      fuzz::broken("fuzz_scan", "an occupied cell farther from its own obstacle than half its diagonal");
    if (c < map.safety().robot_radius - 1e-5 && !map.forbidden(i)) fuzz::broken("fuzz_scan", "a cell inside the radius not forbidden");
  }
  if (occupied != map.occupied_count()) fuzz::broken("fuzz_scan", "the occupied count disagrees with the cells");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auto map = std::make_unique<GridMap>();
  static auto scan = std::make_unique<Scan>();
  fuzz::Input in(data, size);
  GridGeometry g;
  // 2D maps up to 64 x 64 cells; 3D ones smaller (their layers search the
  // whole cube of the window, so a big window on a big 3D map is slow).
  const bool three_d = in.byte() % 8 == 0;
  g.nx = 1 + in.byte() % (three_d ? 16 : 64);
  g.ny = 1 + in.byte() % (three_d ? 16 : 64);
  g.nz = three_d ? 1 + in.byte() % 4 : 1;
  constexpr double kResolutions[] = {0.25, 0.5, 1.0, 0.1, 1e-3, 50.0};
  g.resolution = in.pick(kResolutions);
  g.origin = Vec3(in.number(-50, 50), in.number(-50, 50), in.number(-5, 5));
  SafetyParams safety;
  safety.robot_radius = in.number(0, 3);
  safety.risk_zone = in.number(0, 5);
  safety.risk_weight = in.number(0, 10);
  if (map->configure(g, safety) != Status::kOk) return 0;  // refused geometry: nothing to do
  map->update_layers();
  for (int scans = 0; scans < 8 && !in.empty(); ++scans) {
    scan->origin = g.origin + Vec3(in.number(-5, 70), in.number(-5, 70), in.number(-1, 5)) * g.resolution;
    scan->yaw = in.number(-7, 7);
    scan->angle_min = in.number(-4, 4);
    scan->angle_increment = in.number(-0.1, 0.1);
    scan->range_max = in.number(0, 40);
    constexpr int kBeamCounts[] = {0, 1, 7, 360, Scan::kMaxBeams, Scan::kMaxBeams + 1, -1, 1 << 30};
    scan->beams = in.pick(kBeamCounts);
    const int n = scan->beams < 0 ? 0 : (scan->beams > Scan::kMaxBeams ? Scan::kMaxBeams : scan->beams);
    for (int i = 0; i < n; ++i) scan->ranges[i] = in.byte() < 16 ? in.raw<float>() : static_cast<float>(in.number(0, 40));
    (void)integrate_scan(*map, *scan);
    check_layers(*map);
  }
  return 0;
}
