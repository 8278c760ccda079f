#pragma once
// The paper's environment complexity (Sec. 4.2, Eq. complexity and sdf), which
// sets W, the number of consecutive episodes whose reward must be stable before
// dynamic Q-planning stops training. The obstacles are objects (connected
// groups of occupied cells, dqp/map/obstacle_objects.hpp); every term's
// reading is explained in docs/dynamic-iterations.md.
#include <cstdint>
#include <span>

#include <dqp/geometry.hpp>
#include <dqp/map/grid_map.hpp>
#include <dqp/map/obstacle_objects.hpp>

namespace dqp {

struct ComplexityTerms {
  double grid_size = 0.0;           // cell edge, m
  int num_obstacles = 0;            // obstacles (objects) observed so far
  int occupied_cells = 0;           // the cells they cover (reported, not used)
  double environment_size = 0.0;    // the area the map knows (free or occupied), m^2; m^3 in 3D
  double density = 0.0;             // obstacles per 2 m tile of that area, at most 1: the paper's num_obstacles / grid_size^2
  double goal_distance = 0.0;       // straight start-goal distance, m
  double avg_distance_expected = 0.0;  // mean nearest-neighbour spacing if the obstacles were spread at random, m
  double avg_distance_current = 0.0;   // measured mean nearest-neighbour spacing of the obstacles' centroids, m
  bool spacing_measured = false;    // false: fewer than 2 obstacles, or more than kMaxObstacles (current = expected)
  double sdf = 0.0;                 // avg_distance_current / avg_distance_expected * grid_size
  double max_sdf = 0.0;             // the largest sdf any arrangement can reach (regular packing) * grid_size
  double complexity = 0.0;          // density * goal_distance^2 / avg_distance_expected * min(1, sdf / max_sdf)
  // The rule W was drawn with (QParams), so that a report says all of it:
  // W = clamp(round(window_scale * complexity), window_min, window_max).
  double window_scale = 1.0;
  int window_min = 0;
  int window_max = 0;
};

// `objects` receives the map's obstacles; `cell_mark` and `cell_queue` are
// the caller's scratch of at least map.cell_count() entries (overwritten).
// Cost: one pass over the cells, a flood fill of the occupied ones and a
// bucketed nearest-neighbour search over the objects; allocates nothing.
ComplexityTerms compute_complexity(const GridMap& map, const Vec3& start, const Vec3& goal,
                                   ObstacleObjects& objects, std::span<std::uint8_t> cell_mark,
                                   std::span<std::int32_t> cell_queue);

// W = scale * complexity rounded, clamped to [window_min, window_max].
int stability_window(double complexity, double scale, int window_min, int window_max);

}  // namespace dqp
