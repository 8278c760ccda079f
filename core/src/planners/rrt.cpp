#include <dqp/planners/rrt.hpp>

#include <algorithm>

namespace dqp {

Status RrtPlanner::find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) {
  const GridMap& map = in.map;
  const GridGeometry& g = map.geometry();
  const double radius = map.safety().robot_radius;
  const Vec3 lo = g.origin;
  const Vec3 size(g.nx * g.resolution, g.ny * g.resolution, g.nz * g.resolution);
  const int capacity = static_cast<int>(kMaxTree) - 1;
  const int iterations = std::min(params_.iterations, capacity);
  int count = 0;
  node_[count] = in.start;
  parent_[count++] = -1;
  int goal_parent = -1;
  if (map.segment_clear(in.start, in.goal, radius)) goal_parent = 0;
  int it = 0;
  for (; it < iterations && goal_parent < 0; ++it) {
    if ((it & 63) == 63 && in.deadline_expired()) {
      report.deadline_cut = true;
      break;
    }
    Vec3 sample;
    if (rng.uniform() < params_.goal_bias) {
      sample = in.goal;
    } else {
      // One draw per statement (argument order is unspecified; see pso.cpp).
      const double x = lo.x() + rng.uniform() * size.x();
      const double y = lo.y() + rng.uniform() * size.y();
      const double z = map.is_3d() ? lo.z() + rng.uniform() * size.z() : in.start.z();
      sample = Vec3(x, y, z);
    }
    int nearest = 0;
    double best = (node_[0] - sample).squaredNorm();
    for (int i = 1; i < count; ++i) {
      const double d = (node_[i] - sample).squaredNorm();
      if (d < best) {
        best = d;
        nearest = i;
      }
    }
    const Vec3 from = node_[nearest];
    const Vec3 delta = sample - from;
    const double len = delta.norm();
    if (len < 1e-9) continue;
    const Vec3 to = len > params_.expansion_m ? Vec3(from + delta * (params_.expansion_m / len)) : sample;
    if (!map.segment_clear(from, to, radius)) continue;
    node_[count] = to;
    parent_[count] = nearest;
    const int added = count++;
    if ((in.goal - to).norm() <= params_.expansion_m && map.segment_clear(to, in.goal, radius)) goal_parent = added;
  }
  report.iterations = it;
  report.tree_size = count;
  if (goal_parent < 0) return Status::kNoPath;
  // Back from the goal through the tree, then reverse into start..goal order.
  raw.clear();
  (void)raw.push_back(in.goal);  // raw is empty
  for (int i = goal_parent; i >= 0; i = parent_[i])
    if (!raw.push_back(node_[i])) return Status::kCapacityExceeded;
  reverse(raw);
  return Status::kOk;
}

}  // namespace dqp
