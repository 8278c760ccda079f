#include <dqp/sim/lidar.hpp>

#include <algorithm>
#include <cmath>

namespace dqp::sim {

SimulatedLidar::SimulatedLidar(const LidarParams& params, RayCaster& world, const PoseSource& pose)
    : params_(params), world_(world), pose_(pose), rng_(params.seed, 0x11da5ULL) {
  params_.beams = std::clamp(params_.beams, 1, Scan::kMaxBeams);
}

// Box-Muller on the project PRNG: the same noise on every platform.
double SimulatedLidar::gaussian() {
  const double u1 = std::max(rng_.uniform(), 1e-12);
  const double u2 = rng_.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

bool SimulatedLidar::poll(double t, Scan& scan) {
  if (t + 1e-9 < next_scan_t_) return false;
  next_scan_t_ = t + 1.0 / params_.rate_hz;
  const Vec3 p = pose_.position();
  world_.set_time(t);
  scan.stamp_s = t;
  scan.origin = p;
  scan.yaw = pose_.yaw();
  scan.beams = params_.beams;
  scan.angle_min = -M_PI;
  scan.angle_increment = 2.0 * M_PI / params_.beams;
  scan.range_max = params_.range_max;
  for (int i = 0; i < params_.beams; ++i) {
    const double dropout_draw = rng_.uniform();
    const double noise = gaussian();
    if (dropout_draw < params_.dropout) {
      scan.ranges[i] = 0.0f;  // no return
      continue;
    }
    const double angle = scan.yaw + scan.angle_min + i * scan.angle_increment;
    const double d = world_.cast(p.x(), p.y(), angle, params_.range_max);
    // Nothing within range stays "nothing"; a return gets noise.
    scan.ranges[i] = d >= params_.range_max ? static_cast<float>(params_.range_max)
                                            : static_cast<float>(std::max(0.0, d + params_.noise_sigma * noise));
  }
  return true;
}

}  // namespace dqp::sim
