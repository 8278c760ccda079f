#pragma once
// Geometry types shared by every planner: world-frame points in metres
// (x east, y north, z up), fixed-size Eigen only.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <dqp/capacity.hpp>
#include <dqp/static_vector.hpp>

namespace dqp {

using Vec3 = Eigen::Vector3d;

// A polyline of world points (a raw planner path, or its pruned version).
using Polyline = StaticVector<Vec3, kMaxPath>;

double polyline_length(const Vector<Vec3>& p);
// Reverses the order of the points in place (planners that walk back from the goal).
void reverse(Vector<Vec3>& p);

}  // namespace dqp
