#pragma once
// The reflex: between the planner and the vehicle, independent of the
// planner thread. From the latest scan's returns alone it asks, each setpoint
// period, whether the vehicle could still stop, `stop_gap` short of what lies
// along its commanded velocity (in a corridor of the robot radius plus
// `side_margin`); when it could not, the setpoint brakes to the speed that
// still stops in time, and the node asks for a replan. Something that steps in front of the vehicle
// is braked for in the first setpoint after the scan that shows it, before
// any plan could react.
//
// Deterministic on the scan and the state it is given (a replayed bus log
// brakes at the same setpoints). Allocation-free; the returns of one scan
// are kept (Scan::kMaxBeams points). Cost: one pass over them per setpoint.
#include <cstdint>

#include <dqp/geometry.hpp>
#include <dqp/map/scan.hpp>

namespace dqp {

struct ReflexParams {
  bool enabled = true;
  double robot_radius = 0.4;  // m
  double side_margin = 0.1;   // m beyond the robot radius: the corridor's half width
  double stop_gap = 0.4;      // m between the vehicle's body and the obstacle when it has stopped
  double decel = 3.0;         // m/s^2 the vehicle brakes at
  // s from a setpoint to the vehicle braking: the controller's and the
  // attitude loop's lag (the distance flown meanwhile counts against the gap).
  double reaction_s = 0.1;
};

class Reflex {
 public:
  void configure(const ReflexParams& params);
  // Keeps the returns of `scan` (beams with a range below range_max) as
  // points in the world.
  void take_scan(const Scan& scan);

  // The free distance from `position` along the unit direction `dir` before
  // the corridor of robot_radius + side_margin meets a kept return, less
  // the stop gap (+inf: none; 0: none left).
  double free_distance(const Vec3& position, const Vec3& dir) const;
  // The highest speed from which the vehicle still stops within `free` metres.
  double stoppable_speed(double free) const;

  // Limits the setpoint (position, velocity) for a vehicle at `position`
  // moving at `velocity`: true when it braked, with the setpoint's velocity
  // cut to the stoppable speed along the same direction and its position
  // moved to the vehicle's (so the controller brakes rather than pulls on).
  [[nodiscard]] bool limit(const Vec3& position, const Vec3& velocity, Vec3& setpoint_position, Vec3& setpoint_velocity) const;

 private:
  ReflexParams params_{};
  float x_[Scan::kMaxBeams]{};
  float y_[Scan::kMaxBeams]{};
  int points_ = 0;
};

}  // namespace dqp
