#pragma once
// The protocol's frame against a flight controller's. dqp's frames are
// east-north-up (x east, y north, z up; yaw counter-clockwise from east);
// PX4 and ArduPilot work in north-east-down (x north, y east, z down; yaw
// clockwise from north). A flight controller's end of the bus converts with
// these (docs/can-protocol.md, "The flight controller's frame"). Each
// conversion is its own inverse but for the yaw's wrap; all are exact.
#include <cmath>

#include <dqp/geometry.hpp>

namespace dqp::protocol {

// A position or velocity: swap the horizontal axes, negate the vertical.
inline Vec3 enu_to_ned(const Vec3& enu) { return Vec3(enu.y(), enu.x(), -enu.z()); }
inline Vec3 ned_to_enu(const Vec3& ned) { return Vec3(ned.y(), ned.x(), -ned.z()); }

// A heading, rad, into (-pi, pi]: measured from the other axis, the other way round.
inline double enu_yaw_to_ned(double yaw) {
  const double ned = std::remainder(M_PI / 2 - yaw, 2 * M_PI);
  return ned <= -M_PI ? ned + 2 * M_PI : ned;
}
inline double ned_yaw_to_enu(double yaw) { return enu_yaw_to_ned(yaw); }

}  // namespace dqp::protocol
