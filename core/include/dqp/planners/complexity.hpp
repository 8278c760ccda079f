#pragma once
// The paper's environment complexity (Sec. 4.2, Eq. complexity and sdf), which
// sets W, the number of consecutive episodes whose reward must be stable before
// dynamic Q-planning stops training. The obstacles are objects (connected
// groups of occupied cells, dqp/map/obstacle_objects.hpp); every term's
// reading is explained in docs/dynamic-iterations.md.
#include <cstdint>
#include <span>

#include "dqp/geometry.hpp"
#include "dqp/map/grid_map.hpp"
#include "dqp/map/obstacle_objects.hpp"

namespace dqp {

struct ComplexityTerms {
  double grid_size = 0.0;           // cell edge, m
  int num_obstacles = 0;            // obstacles (objects) observed so far
  int occupied_cells = 0;           // the cells they cover (reported, not used)
  double density = 0.0;             // share of the map the obstacles cover: the paper's num_obstacles / grid_size^2
  double goal_distance = 0.0;       // straight start-goal distance, m
  double avg_distance_expected = 0.0;  // mean nearest-neighbour spacing if the obstacles were spread at random, m
  double avg_distance_current = 0.0;   // measured mean nearest-neighbour spacing of the obstacles' centroids, m
  bool spacing_measured = false;    // false: fewer than 2 obstacles, or more than kMaxObstacles (current = expected)
  double sdf = 0.0;                 // avg_distance_current / avg_distance_expected * grid_size
  double max_sdf = 0.0;             // the largest sdf any arrangement can reach (regular packing) * grid_size
  double complexity = 0.0;          // density * goal_distance^2 / avg_distance_expected * min(1, sdf / max_sdf)
};

// `objects` receives the map's obstacles; `cell_mark` and `cell_queue` are
// the caller's scratch of at least map.cell_count() entries (overwritten).
// Cost: one pass over the cells, a flood fill of the occupied ones and a
// bucketed nearest-neighbour search over the objects; allocates nothing.
ComplexityTerms compute_complexity(const GridMap& map, const Vec3& start, const Vec3& goal,
                                   ObstacleObjects& objects, std::span<std::uint8_t> cell_mark,
                                   std::span<std::int32_t> cell_queue);

// W = complexity rounded, clamped to [window_min, window_max].
int stability_window(double complexity, int window_min, int window_max);

}  // namespace dqp
