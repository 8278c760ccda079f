#include "dqp/planners/complexity.hpp"

#include <algorithm>
#include <cmath>

namespace dqp {

namespace {

// Mean nearest-neighbour spacing of points spread at random (Poisson) and the
// largest ratio to it that any arrangement reaches (regular packing):
// Clark & Evans (1954) in the plane; the 3D analogues for a volume.
constexpr double kPoissonNn2d = 0.5;          // * sqrt(area / n)
constexpr double kMaxRatio2d = 2.1491;        // hexagonal packing
constexpr double kPoissonNn3d = 0.55396;      // * cbrt(volume / n)
constexpr double kMaxRatio3d = 2.0262;        // face-centred cubic packing

// Distance from occupied cell `c` to the nearest other occupied cell centre,
// searching square shells outwards until no closer cell can exist.
double nearest_occupied(const GridMap& map, const CellCoord& c) {
  const GridGeometry& g = map.geometry();
  const int max_ring = std::max({g.nx, g.ny, g.nz});
  double best2 = -1.0;
  for (int ring = 1; ring <= max_ring; ++ring) {
    if (best2 >= 0.0 && static_cast<double>(ring - 1) * (ring - 1) >= best2) break;
    const int rz = map.is_3d() ? ring : 0;
    for (int z = c.z - rz; z <= c.z + rz; ++z) {
      for (int y = c.y - ring; y <= c.y + ring; ++y) {
        for (int x = c.x - ring; x <= c.x + ring; ++x) {
          const int shell = std::max({std::abs(x - c.x), std::abs(y - c.y), std::abs(z - c.z)});
          if (shell != ring) continue;
          const CellCoord o{x, y, z};
          if (!map.in_bounds(o) || map.state(map.index(o)) != CellState::kOccupied) continue;
          const double dx = x - c.x, dy = y - c.y, dz = z - c.z;
          const double d2 = dx * dx + dy * dy + dz * dz;
          if (best2 < 0.0 || d2 < best2) best2 = d2;
        }
      }
    }
  }
  return best2 < 0.0 ? -1.0 : std::sqrt(best2) * map.resolution();
}

}  // namespace

ComplexityTerms compute_complexity(const GridMap& map, const Vec3& start, const Vec3& goal) {
  ComplexityTerms t;
  const GridGeometry& g = map.geometry();
  t.grid_size = g.resolution;
  t.num_obstacles = map.occupied_count();
  t.density = static_cast<double>(t.num_obstacles) / map.cell_count();
  Vec3 d = goal - start;
  if (!map.is_3d()) d.z() = 0.0;
  t.goal_distance = d.norm();
  if (t.num_obstacles < 2) return t;  // no spacing to speak of: complexity 0, W = window_min

  const double res = g.resolution;
  double max_ratio;
  if (map.is_3d()) {
    const double volume = g.nx * res * g.ny * res * g.nz * res;
    t.avg_distance_expected = kPoissonNn3d * std::cbrt(volume / t.num_obstacles);
    max_ratio = kMaxRatio3d;
  } else {
    const double area = g.nx * res * g.ny * res;
    t.avg_distance_expected = kPoissonNn2d * std::sqrt(area / t.num_obstacles);
    max_ratio = kMaxRatio2d;
  }
  double sum = 0.0;
  int n = 0;
  for (int i = 0; i < map.cell_count(); ++i) {
    if (map.state(i) != CellState::kOccupied) continue;
    const double nn = nearest_occupied(map, map.coord(i));
    if (nn > 0.0) {
      sum += nn;
      ++n;
    }
  }
  t.avg_distance_current = n > 0 ? sum / n : t.avg_distance_expected;
  t.sdf = t.avg_distance_current / t.avg_distance_expected * t.grid_size;
  t.max_sdf = max_ratio * t.grid_size;
  t.complexity = t.density * (t.goal_distance * t.goal_distance / t.avg_distance_expected) * (t.sdf / t.max_sdf);
  return t;
}

int stability_window(double complexity, int window_min, int window_max) {
  if (!(complexity > 0.0)) return window_min;  // also catches NaN
  const double w = std::round(complexity);
  if (w < window_min) return window_min;
  if (w > window_max) return window_max;
  return static_cast<int>(w);
}

}  // namespace dqp
