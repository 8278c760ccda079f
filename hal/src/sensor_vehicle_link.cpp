#include <dqp/hal/sensor_vehicle_link.hpp>

#include <algorithm>
#include <cmath>

namespace dqp::hal {

void SensorVehicleLink::pose_at(double t, Vec3& position, double& yaw) const {
  // From the newest state back to the first at or before t.
  int later = newest_;
  for (int k = 1; k < kept_; ++k) {
    const int earlier = (newest_ - k + kStates) % kStates;
    if (state_at_[earlier] <= t) {
      const double span = state_at_[later] - state_at_[earlier];
      const double f = span > 0.0 ? std::clamp((t - state_at_[earlier]) / span, 0.0, 1.0) : 1.0;
      const protocol::VehicleState& a = states_[earlier];
      const protocol::VehicleState& b = states_[later];
      position = a.position + f * (b.position - a.position);
      yaw = a.yaw + f * std::remainder(b.yaw - a.yaw, 2.0 * M_PI);
      return;
    }
    later = earlier;
  }
  position = states_[later].position;  // older than every state kept (or the only one)
  yaw = states_[later].yaw;
}

void SensorVehicleLink::deskew(Scan& scan, double end_s, double duration_s) {
  pose_at(end_s - 0.5 * duration_s, scan.origin, scan.yaw);
  const int n = scan.beams;
  if (duration_s <= 0.0 || n <= 0) return;  // measured at once
  std::fill(deskewed_, deskewed_ + n, 0.0f);
  constexpr double kTurn = 2.0 * M_PI;
  for (int i = 0; i < n; ++i) {
    const float r = scan.ranges[i];
    if (!(r > 0.0f) || r >= scan.range_max) continue;  // no return: nothing to place
    const double ccw = scan.angle_min + i * scan.angle_increment;
    const double cw = std::fmod(kTurn - std::fmod(ccw, kTurn), kTurn);
    Vec3 at;
    double yaw = 0.0;
    pose_at(end_s - duration_s + duration_s * cw / kTurn, at, yaw);
    const double dx = at.x() + r * std::cos(yaw + ccw) - scan.origin.x();
    const double dy = at.y() + r * std::sin(yaw + ccw) - scan.origin.y();
    const double range = std::hypot(dx, dy);
    if (range >= scan.range_max) continue;
    double bearing = std::fmod(std::atan2(dy, dx) - scan.yaw - scan.angle_min, kTurn);
    if (bearing < 0.0) bearing += kTurn;
    const int j = static_cast<int>(std::lround(bearing / scan.angle_increment)) % n;
    if (deskewed_[j] <= 0.0f || range < deskewed_[j]) deskewed_[j] = static_cast<float>(range);
  }
  std::copy(deskewed_, deskewed_ + n, scan.ranges);
}

int SensorVehicleLink::pump(std::int64_t timeout_ns) {
  const int frames = bus_.pump(timeout_ns);
  const double now = node_now_(clock_context_);
  if (sensor_.pump(now, have_state_ ? &states_[newest_] : nullptr)) {
    sweep_ready_ = true;  // a newer sweep replaces one not yet taken
    sweep_at_ = now;
    return frames + 1;
  }
  return frames;
}

bool SensorVehicleLink::poll(double up_to, NodeInput& input, Scan& scan) {
  if (sweep_ready_ && have_state_ && sweep_at_ <= up_to) {
    sweep_ready_ = false;
    sensor_.take(scan);
    scan.stamp_s = sweep_at_;
    deskew(scan, sweep_at_, sensor_.sweep_duration_s());
    input = NodeInput{};
    input.kind = NodeInput::Kind::kScan;
    input.time_s = sweep_at_;
    ++delivered_;
    return true;
  }
  while (bus_.poll(up_to, input, scan)) {
    if (input.kind == NodeInput::Kind::kScan) {
      ++bus_scans_dropped_;
      continue;
    }
    if (input.kind == NodeInput::Kind::kState) {
      newest_ = (newest_ + 1) % kStates;
      states_[newest_] = input.state;
      state_at_[newest_] = input.time_s;
      kept_ = kept_ < kStates ? kept_ + 1 : kStates;
      have_state_ = true;
    }
    return true;
  }
  return false;
}

}  // namespace dqp::hal
