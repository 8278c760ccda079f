#include <cmath>

#include <dqp/map/grid_map.hpp>
#include <dqp/map/scan.hpp>

namespace dqp {

namespace {

constexpr double kMinRange = 0.05;  // returns closer than this are the airframe, not the world

// What one walk along a beam does: the first walk of a scan marks the
// returns, the second the cells the beams passed through (a return wins over
// a pass in the same scan, whatever the order of the beams).
enum class Walk : std::uint8_t { kReturns, kPasses };

// Walks the cells from `from` (inside the map: its cell is `start`) along
// `dir` for `length` metres (Amanatides-Woo); the end cell holds the return
// if `hit`.
void trace(GridMap& map, const Vec3& from, const CellCoord& start, double dx, double dy, double length, bool hit,
           Walk walk, ScanUpdate& out) {
  const GridGeometry& g = map.geometry();
  const double r = g.resolution;
  const double gx = (from.x() - g.origin.x()) / r, gy = (from.y() - g.origin.y()) / r;
  int cx = start.x, cy = start.y;
  const int cz = start.z;
  const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
  const double inf = 1e300;
  const double delta_x = dx != 0 ? r / std::fabs(dx) : inf, delta_y = dy != 0 ? r / std::fabs(dy) : inf;
  double next_x = dx != 0 ? ((dx > 0 ? cx + 1 - gx : gx - cx) * r) / std::fabs(dx) : inf;
  double next_y = dy != 0 ? ((dy > 0 ? cy + 1 - gy : gy - cy) * r) / std::fabs(dy) : inf;
  double enter = 0.0;  // where the walk entered the cell, m along the beam
  for (;;) {
    const CellCoord c{cx, cy, cz};
    if (!map.in_bounds(c)) return;
    const double exit = next_x < next_y ? next_x : next_y;
    const bool last = exit >= length;
    if (last && hit) {
      if (walk == Walk::kPasses) return;
      // The return itself is the obstacle, to a sixteenth of a cell; a point
      // rounded just past the edge of the traversed cell still lands in it.
      Vec3 at = from + Vec3(dx, dy, 0.0) * length;
      const Vec3 lo = map.cell_center(c).array() - 0.5 * r, hi = map.cell_center(c).array() + 0.5 * r;
      at = at.cwiseMax(lo).cwiseMin(hi - Vec3::Constant(1e-9 * r));
      const GridMap::Added added = map.observe_return(at);
      if (added == GridMap::Added::kCell) ++out.new_occupied;
      if (added != GridMap::Added::kNothing) ++out.new_obstacle_points;
      return;
    }
    if (walk == Walk::kPasses) {
      const Vec3 dir(dx, dy, 0.0);
      const GridMap::Passed passed = map.observe_pass(c, from + dir * enter, from + dir * (last ? length : exit));
      if (passed == GridMap::Passed::kSeenFree) ++out.new_free;
      if (passed == GridMap::Passed::kFreed) ++out.freed;
    }
    if (last) return;
    enter = exit;
    if (next_x < next_y) {
      next_x += delta_x;
      cx += step_x;
    } else {
      next_y += delta_y;
      cy += step_y;
    }
  }
}

}  // namespace

ScanUpdate integrate_scan(GridMap& map, const Scan& scan) {
  ScanUpdate out;
  // A sensor outside the map (or at no finite place) adds nothing: the map
  // covers the area the vehicle flies in, and its beams start where it is.
  CellCoord start;
  if (!map.world_to_cell(scan.origin, start)) {
    map.update_layers();
    return out;
  }
  const int beams = scan.beams < 0 ? 0 : (scan.beams > Scan::kMaxBeams ? Scan::kMaxBeams : scan.beams);
  map.begin_scan();
  for (const Walk walk : {Walk::kReturns, Walk::kPasses}) {
    for (int i = 0; i < beams; ++i) {
      const double range = scan.ranges[i];
      if (!(range > kMinRange)) continue;  // dropout (also NaN)
      const double angle = scan.yaw + scan.angle_min + i * scan.angle_increment;
      if (!std::isfinite(angle)) continue;
      const bool hit = range < scan.range_max;
      if (walk == Walk::kReturns && !hit) continue;
      trace(map, scan.origin, start, std::cos(angle), std::sin(angle), hit ? range : scan.range_max, hit, walk, out);
    }
  }
  map.update_layers();
  return out;
}

}  // namespace dqp
