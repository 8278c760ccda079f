#include <dqp/planners/pso.hpp>

#include <algorithm>
#include <cmath>

namespace dqp {

bool PsoPlanner::fit(const PlanInput& in, const Vec3* cp) {
  // At most kMaxControlPoints + 2 knots in a Polyline of kMaxPath: they fit.
  static_assert(kMaxControlPoints + 2 <= static_cast<int>(kMaxPath));
  knots_.clear();
  (void)knots_.push_back(in.start);
  for (int k = 0; k < points_; ++k) (void)knots_.push_back(cp[k]);
  (void)knots_.push_back(in.goal);
  return spline_.fit(knots_);
}

double PsoPlanner::cost(const GridMap& map, const PlanInput& in, const Vec3* cp, double* violation) {
  constexpr double kHuge = 1e30;
  if (!fit(in, cp)) {
    if (violation) *violation = 1.0;
    return kHuge;
  }
  const double radius = std::max(map.safety().robot_radius, 1e-6);
  const int per_interval = std::max(2, params_.samples / static_cast<int>(spline_.intervals()));
  double length = 0.0, penetration = 0.0;
  int samples = 0;
  Vec3 prev = in.start;
  for (std::size_t i = 0; i < spline_.intervals(); ++i) {
    const double h = spline_.interval_length(i);
    for (int k = 1; k <= per_interval; ++k) {
      const Vec3 p = spline_.eval(i, h * k / per_interval);
      length += (p - prev).norm();
      prev = p;
      ++samples;
      penetration += map.contains(p) ? std::max(0.0, 1.0 - map.clearance_at(p) / radius) : 1.0;
    }
  }
  const double v = penetration / samples;
  if (violation) *violation = v;
  return length * (1.0 + params_.violation_weight * v);
}

double PsoPlanner::seed_swarm(const PlanInput& in, Rng& rng, const Bounds& b, int particles) {
  auto random_point = [&]() {
    // One draw per statement: the order of function arguments is unspecified
    // (GCC differs between x86_64 and aarch64), the order of statements is not.
    const double x = rng.uniform(b.lo.x(), b.hi.x());
    const double y = rng.uniform(b.lo.y(), b.hi.y());
    const double z = b.planar ? in.start.z() : rng.uniform(b.lo.z(), b.hi.z());
    return Vec3(x, y, z);
  };
  double global_cost = 1e300;
  for (int p = 0; p < particles; ++p) {
    for (int k = 0; k < points_; ++k) {
      position_[p][k] = random_point();
      velocity_[p][k] = Vec3::Zero();
      personal_best_[p][k] = position_[p][k];
    }
    personal_cost_[p] = cost(in.map, in, position_[p], nullptr);
    if (personal_cost_[p] < global_cost) {
      global_cost = personal_cost_[p];
      std::copy(personal_best_[p], personal_best_[p] + points_, global_best_);
    }
  }
  return global_cost;
}

void PsoPlanner::move_particle(int p, const Bounds& b, double inertia, Rng& rng) {
  for (int k = 0; k < points_; ++k) {
    Vec3& x = position_[p][k];
    Vec3& v = velocity_[p][k];
    for (int d = 0; d < (b.planar ? 2 : 3); ++d) {
      const double r1 = rng.uniform();
      const double r2 = rng.uniform();
      v[d] = inertia * v[d] + params_.personal * r1 * (personal_best_[p][k][d] - x[d]) +
             params_.global * r2 * (global_best_[k][d] - x[d]);
      v[d] = std::clamp(v[d], -b.vmax[d], b.vmax[d]);
      x[d] += v[d];
      // Leaving the map: stop at the edge and bounce (velocity mirrored).
      if (x[d] < b.lo[d] || x[d] > b.hi[d]) {
        x[d] = std::clamp(x[d], b.lo[d], b.hi[d]);
        v[d] = -v[d];
      }
    }
  }
}

Status PsoPlanner::sample_best(const PlanInput& in, Vector<Vec3>& raw) {
  const GridMap& map = in.map;
  if (!fit(in, global_best_)) return Status::kNoPath;
  raw.clear();
  (void)raw.push_back(in.start);  // raw is empty
  const double radius = map.safety().robot_radius;
  for (std::size_t i = 0; i < spline_.intervals(); ++i) {
    const double h = spline_.interval_length(i);
    const int steps = std::max(1, static_cast<int>(std::ceil(h / (0.5 * map.resolution()))));
    for (int k = 1; k <= steps; ++k) {
      const Vec3 p = (i + 1 == spline_.intervals() && k == steps) ? in.goal : spline_.eval(i, h * k / steps);
      if (!map.segment_clear(raw.back(), p, radius)) return Status::kNoPath;
      if (!raw.push_back(p)) return Status::kCapacityExceeded;
    }
  }
  return Status::kOk;
}

Status PsoPlanner::find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) {
  const GridGeometry& g = in.map.geometry();
  const int particles = std::clamp(params_.particles, 1, kMaxParticles);
  points_ = std::clamp(params_.control_points, 1, kMaxControlPoints);
  Bounds b;
  b.lo = g.origin;
  b.hi = b.lo + Vec3(g.nx, g.ny, g.nz) * g.resolution;
  b.planar = !in.map.is_3d();
  b.vmax = (b.hi - b.lo) * params_.max_velocity_fraction;
  double global_cost = seed_swarm(in, rng, b, particles);
  double inertia = params_.inertia;
  for (int it = 0; it < params_.iterations; ++it) {
    if (in.deadline_expired()) {
      report.deadline_cut = true;
      break;
    }
    for (int p = 0; p < particles; ++p) {
      move_particle(p, b, inertia, rng);
      const double c = cost(in.map, in, position_[p], nullptr);
      if (c < personal_cost_[p]) {
        personal_cost_[p] = c;
        std::copy(position_[p], position_[p] + points_, personal_best_[p]);
        if (c < global_cost) {
          global_cost = c;
          std::copy(position_[p], position_[p] + points_, global_best_);
        }
      }
    }
    inertia *= params_.damping;
  }
  report.iterations = params_.iterations;
  report.best_cost = global_cost;
  return sample_best(in, raw);
}

}  // namespace dqp
