#pragma once
// What the refinement (refine.hpp) turns a planner's path into: a trajectory
// sampled at a fixed arc length, and the lengths it measured on the way.
#include <dqp/capacity.hpp>
#include <dqp/geometry.hpp>
#include <dqp/static_vector.hpp>

namespace dqp {

struct TrajectorySample {
  Vec3 position = Vec3::Zero();
  double s = 0.0;          // arc length from the start, m
  double heading = 0.0;    // yaw of the tangent, rad (x east = 0, counter-clockwise)
  double curvature = 0.0;  // 1/m
  bool known = true;       // false where the sample lies in a cell never observed
};
using Trajectory = StaticVector<TrajectorySample, kMaxPath>;

struct RefineReport {
  double path_length_m = 0.0;     // smoothed trajectory
  double raw_length_m = 0.0;      // what the planner itself returned
  double pruned_length_m = 0.0;   // after line-of-sight pruning
  double unknown_length_m = 0.0;  // part of the trajectory through unobserved cells
  int spline_fallback_segments = 0;  // spline pieces replaced by the pruned polyline
};

}  // namespace dqp
