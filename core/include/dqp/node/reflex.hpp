#pragma once
// The reflex: between the planner and the vehicle, independent of the
// planner thread. From the latest scan alone it asks, each setpoint period,
// whether the vehicle could still stop `stop_gap` short of a return in its
// corridor: the trajectory ahead (or, with none, the line of its commanded
// velocity), robot radius + `side_margin` wide. When it could not, the
// setpoint brakes to the speed that still stops in time, and the node asks
// for a replan. It also yields: when a moving object (moving_objects.hpp),
// kept on its course, would come within `yield_margin` of the vehicle
// going on along its trajectory in the next `yield_horizon_s`, the vehicle
// stops and lets it pass, and goes on only once the way is clear by a
// further margin; when it would meet the stopped vehicle too, the vehicle
// gets out of the way: of a ring of directions at the aside speed (each
// within what the scan shows free), the velocity that keeps the most room
// from every moving object. Where the vehicle itself heads (pulled back to
// its trajectory, blown by a gust) it must be able to stop too. Something
// that steps in front of the vehicle is braked for in the first setpoint
// after the scan that shows it, before any plan could react.
//
// Deterministic on the scans and states it is given (a replayed bus log
// brakes at the same setpoints); its one memory between setpoints is
// whether the last one yielded. Allocation-free; the returns of one scan are
// kept (Scan::kMaxBeams points). Cost per setpoint: the returns against the
// trajectory's samples within the stopping distance, the moving objects
// against the trajectory over the horizon, and when getting out of the way
// 16 directions' corridors and horizons.
#include <cstdint>

#include <dqp/geometry.hpp>
#include <dqp/map/scan.hpp>
#include <dqp/node/moving_objects.hpp>
#include <dqp/trajectory/trajectory.hpp>

namespace dqp {

struct ReflexParams {
  bool enabled = true;
  double robot_radius = 0.4;  // m
  // m beyond the robot radius: the corridor's half width. None: the mission
  // itself may fly a trajectory kept only at the robot radius (tight).
  double side_margin = 0.0;
  double stop_gap = 0.4;      // m between the vehicle's body and the obstacle when it has stopped
  double decel = 3.0;         // m/s^2 the vehicle brakes at
  // s from a scan to the vehicle braking: one setpoint period, and the
  // controller's and attitude loop's lag (the distance flown meanwhile
  // counts against the gap).
  double reaction_s = 0.12;
  bool yield = true;          // stop for moving objects that would cross the trajectory
  double yield_margin = 0.3;  // m between the vehicle's and the object's outlines
  double yield_horizon_s = 2.5;
  double aside_speed = 1.0;   // m/s, stepping out of a moving object's way
  // m beyond the robot radius kept from the scan's returns off the
  // trajectory (stepping aside, or taking out what points at an object).
  double aside_margin = 0.2;
};

// The part of the trajectory the vehicle flies next: samples [from, end).
struct ReflexPath {
  const TrajectorySample* samples = nullptr;
  std::size_t from = 0, end = 0;
};

// What the reflex did to a setpoint: nothing; braked for a return in the
// corridor (the node asks for a replan); or made way for a moving object
// (stopped, stepped aside, or took out what pointed at it: no replan, the
// object passes).
enum class ReflexAction : std::uint8_t { kNone, kBrake, kYield };

class Reflex {
 public:
  void configure(const ReflexParams& params);
  // Keeps the returns of `scan` (beams with a range below range_max) as
  // points in the world, and follows the moving objects in it; `map` as it
  // was before the scan (moving_objects.hpp; null: none counts as moving).
  void take_scan(const Scan& scan, const GridMap* map = nullptr);

  // The free distance from `position` along the unit direction `dir` (a
  // corridor of robot_radius + `side_margin`), or back to `path` and along
  // it (robot_radius + params' side_margin), before the corridor meets a
  // kept return, less the stop gap (+inf: none; 0: none left).
  double free_distance(const Vec3& position, const Vec3& dir, double side_margin) const;
  double free_distance(const Vec3& position, const ReflexPath& path) const;
  // What the moving objects ask of the vehicle flying `path` (or from
  // `position` along `dir`), from `now_speed` up to `speed`: to stop, and
  // when one would meet the stopped vehicle too, to get out of its way.
  struct Yield {
    bool stop = false;
    bool step_aside = false;
  };
  // `margin`: the room kept between the outlines (m).
  Yield yield_to(const Vec3& position, const Vec3& dir, const ReflexPath& path, double speed, double now_speed,
                 double margin) const;
  // The velocity (from the vehicle's `now`) that keeps the most room from
  // the moving objects over two horizons: standing still, or one of a ring
  // of directions at the aside speed, within the scan's room.
  Vec3 escape(const Vec3& position, const Vec3& now) const;
  // Cuts `velocity` to what still stops short of the scan's returns along it.
  void cap_to_scan(const Vec3& position, Vec3& velocity) const;
  const MovingObjects& objects() const { return objects_; }
  // The highest speed from which the vehicle still stops within `free` metres.
  double stoppable_speed(double free) const;

  // Limits the setpoint (position, velocity) for a vehicle at `position`
  // moving at `velocity`. Braking or stopping, the setpoint's velocity is cut
  // to the stoppable speed along the same direction (or steps aside) and
  // its position is the vehicle's (so the controller brakes rather than pulls on).
  [[nodiscard]] ReflexAction limit(const Vec3& position, const Vec3& velocity, const ReflexPath& path,
                                   Vec3& setpoint_position, Vec3& setpoint_velocity);

 private:
  // Metres along `dir` before a corridor `reach` wide meets a kept return.
  double corridor_hit(const Vec3& position, const Vec3& dir, double reach) const;
  double room_over_horizon(const Vec3& position, const Vec3& now, const Vec3& target) const;

  ReflexParams params_{};
  float x_[Scan::kMaxBeams]{};
  float y_[Scan::kMaxBeams]{};
  int points_ = 0;
  bool yielding_ = false;  // the last setpoint stopped for a moving object
  MovingObjects objects_;
};

}  // namespace dqp
