#include <dqp/planners/complexity.hpp>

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

}  // namespace

ComplexityTerms compute_complexity(const GridMap& map, const Vec3& start, const Vec3& goal,
                                   ObstacleObjects& objects, std::span<std::uint8_t> cell_mark,
                                   std::span<std::int32_t> cell_queue) {
  ComplexityTerms t;
  t.grid_size = map.geometry().resolution;
  t.occupied_cells = map.occupied_count();
  objects.find(map, cell_mark, cell_queue);
  t.num_obstacles = objects.count();
  t.density = objects.density();
  Vec3 d = goal - start;
  if (!map.is_3d()) d.z() = 0.0;
  t.goal_distance = d.norm();
  if (t.num_obstacles < 2) return t;  // no spacing to speak of: complexity 0, W = window_min

  t.environment_size = objects.known_size();
  const double max_ratio = map.is_3d() ? kMaxRatio3d : kMaxRatio2d;
  t.avg_distance_expected = map.is_3d() ? kPoissonNn3d * std::cbrt(t.environment_size / t.num_obstacles)
                                        : kPoissonNn2d * std::sqrt(t.environment_size / t.num_obstacles);
  // Past the board's centroid capacity the arrangement is not measured: the
  // spacing term takes its value for obstacles spread at random.
  t.spacing_measured = !objects.overflow();
  t.avg_distance_current = t.spacing_measured ? objects.mean_nearest_spacing() : t.avg_distance_expected;
  t.sdf = t.avg_distance_current / t.avg_distance_expected * t.grid_size;
  t.max_sdf = max_ratio * t.grid_size;
  // At most 1: near the map's edges a few obstacles can lie further apart than
  // any packing of the whole area would put them.
  const double spread = std::min(1.0, t.sdf / t.max_sdf);
  t.complexity = t.density * (t.goal_distance * t.goal_distance / t.avg_distance_expected) * spread;
  return t;
}

int stability_window(double complexity, double scale, int window_min, int window_max) {
  const double w = std::round(scale * complexity);
  if (!(w > 0.0)) return window_min;  // also catches NaN
  if (w < window_min) return window_min;
  if (w > window_max) return window_max;
  return static_cast<int>(w);
}

}  // namespace dqp
