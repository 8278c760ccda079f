#pragma once
// One 2D LIDAR sweep, the same type whether it comes from the simulated LIDAR
// or from the CAN bus. Beam i points at yaw + angle_min + i * angle_increment
// (world frame, radians, counter-clockwise from east) from `origin`.
#include <cstdint>

#include <dqp/capacity.hpp>
#include <dqp/geometry.hpp>

namespace dqp {

struct Scan {
  static constexpr int kMaxBeams = kMaxScanBeams;  // the board file's max_scan_beams
  double stamp_s = 0.0;
  Vec3 origin = Vec3::Zero();
  double yaw = 0.0;
  double angle_min = 0.0;
  double angle_increment = 0.0;
  double range_max = 10.0;
  int beams = 0;
  // Metres. A value <= 0 or NaN is a dropout (no return); >= range_max means
  // nothing within range along that beam.
  float ranges[kMaxBeams]{};
};

struct ScanUpdate {
  int new_occupied = 0;   // cells that became occupied
  int new_obstacle_points = 0;  // returns that marked a new sub-cell (in a new cell or an occupied one)
  int new_free = 0;       // unknown cells seen free
  int freed = 0;          // occupied cells the scan saw through often enough to free them
};

class GridMap;
// Ray-casts every beam into the map as evidence (GridMap::observe_return,
// observe_pass): the point of a return becomes an obstacle (its sub-cell; its
// cell becomes occupied), cells a beam crossed are seen free, and an occupied
// one seen through in enough scans is freed. A beam with no return (a range
// at or beyond range_max) sees free up to range_max and no further; a dropout
// sees nothing. Then updates the safety layers where anything changed.
// Cost: two walks of each beam through the grid (returns, then passes).
ScanUpdate integrate_scan(GridMap& map, const Scan& scan);

}  // namespace dqp
