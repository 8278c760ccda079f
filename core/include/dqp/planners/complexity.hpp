#pragma once
// The paper's environment complexity (Sec. 4.2, Eq. complexity and sdf), which
// sets W, the number of consecutive episodes whose reward must be stable before
// dynamic Q-planning stops training. Every term's reading is explained in
// docs/dynamic-iterations.md.
#include "dqp/geometry.hpp"
#include "dqp/map/grid_map.hpp"

namespace dqp {

struct ComplexityTerms {
  double grid_size = 0.0;           // cell edge, m
  int num_obstacles = 0;            // occupied cells observed so far
  double density = 0.0;             // num_obstacles / cells in the map: the paper's num_obstacles / grid_size^2
  double goal_distance = 0.0;       // straight start-goal distance, m
  double avg_distance_expected = 0.0;  // mean nearest-neighbour spacing if the obstacles were spread at random, m
  double avg_distance_current = 0.0;   // measured mean nearest-neighbour spacing, m
  double sdf = 0.0;                 // avg_distance_current / avg_distance_expected * grid_size
  double max_sdf = 0.0;             // the largest sdf any arrangement can reach (regular packing) * grid_size
  double complexity = 0.0;          // density * goal_distance^2 / avg_distance_expected * sdf / max_sdf
};

ComplexityTerms compute_complexity(const GridMap& map, const Vec3& start, const Vec3& goal);

// W = complexity rounded, clamped to [window_min, window_max].
int stability_window(double complexity, int window_min, int window_max);

}  // namespace dqp
