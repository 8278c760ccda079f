#include <dqp/node/reflex.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dqp {

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();
// Below this commanded speed (m/s) there is nothing to brake.
constexpr double kStill = 0.05;

}  // namespace

void Reflex::configure(const ReflexParams& params) {
  params_ = params;
  points_ = 0;
}

void Reflex::take_scan(const Scan& scan) {
  points_ = 0;
  const int beams = std::clamp(scan.beams, 0, Scan::kMaxBeams);
  for (int i = 0; i < beams; ++i) {
    const double r = scan.ranges[i];
    if (!(r > 0.0) || r >= scan.range_max) continue;  // a dropout, or nothing within range
    const double a = scan.yaw + scan.angle_min + i * scan.angle_increment;
    x_[points_] = static_cast<float>(scan.origin.x() + r * std::cos(a));
    y_[points_] = static_cast<float>(scan.origin.y() + r * std::sin(a));
    ++points_;
  }
}

double Reflex::free_distance(const Vec3& position, const Vec3& dir) const {
  const double reach = params_.robot_radius + params_.side_margin;
  double free = kNever;
  for (int i = 0; i < points_; ++i) {
    const double rx = x_[i] - position.x(), ry = y_[i] - position.y();
    const double ahead = rx * dir.x() + ry * dir.y();
    if (ahead <= 0.0) continue;
    const double side = std::fabs(rx * dir.y() - ry * dir.x());
    if (side >= reach) continue;
    // Where the corridor's round front first touches the point.
    free = std::min(free, ahead - std::sqrt(reach * reach - side * side));
  }
  return std::max(free - params_.stop_gap, 0.0);
}

double Reflex::stoppable_speed(double free) const {
  // v * reaction + v^2 / (2 decel) = free, solved for v >= 0.
  const double a = params_.decel, tau = params_.reaction_s;
  return free <= 0.0 ? 0.0 : a * (std::sqrt(tau * tau + 2.0 * free / a) - tau);
}

bool Reflex::limit(const Vec3& position, const Vec3& velocity, Vec3& setpoint_position, Vec3& setpoint_velocity) const {
  if (!params_.enabled || points_ == 0) return false;
  const Vec3 commanded(setpoint_velocity.x(), setpoint_velocity.y(), 0.0);
  const double speed = commanded.norm();
  if (speed < kStill) return false;
  const Vec3 dir = commanded / speed;
  // The vehicle may be faster along that direction than commanded (wind, a
  // plan that just slowed down): it is its speed that has to stop.
  const double moving = std::max(speed, velocity.x() * dir.x() + velocity.y() * dir.y());
  const double allowed = stoppable_speed(free_distance(position, dir));
  if (moving <= allowed) return false;
  const double z = setpoint_position.z();
  setpoint_position = Vec3(position.x(), position.y(), z);
  setpoint_velocity = dir * std::min(speed, allowed);
  setpoint_velocity.z() = 0.0;
  return true;
}

}  // namespace dqp
