// The node's reflex (core/node/reflex.hpp): braking for what the latest scan
// shows along the commanded velocity.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include <dqp/node/reflex.hpp>

namespace dqp {

namespace {

// A scan from `origin` whose only return is the beam nearest `angle`, at `range`.
std::unique_ptr<Scan> one_return(const Vec3& origin, double angle, double range) {
  auto scan = std::make_unique<Scan>();
  scan->origin = origin;
  scan->beams = 360;
  scan->angle_min = -M_PI;
  scan->angle_increment = 2 * M_PI / 360;
  scan->range_max = 10.0;
  for (int i = 0; i < scan->beams; ++i) scan->ranges[i] = 10.0f;
  scan->ranges[static_cast<int>(std::lround((angle + M_PI) / scan->angle_increment)) % 360] = static_cast<float>(range);
  return scan;
}

Reflex reflex_with(const ReflexParams& p) {
  Reflex r;
  r.configure(p);
  return r;
}

}  // namespace

TEST(Reflex, BrakesForWhatIsAheadNotBesideOrBehind) {
  const ReflexParams p;
  Reflex reflex = reflex_with(p);
  const Vec3 at(0, 0, 3), flying(2, 0, 0);
  for (const auto& [angle, range, brakes] : {std::tuple{0.0, 1.5, true}, {M_PI / 2, 0.7, false}, {M_PI, 0.7, false},
                                             {0.0, 6.0, false}, {std::atan2(0.6, 1.5), std::hypot(0.6, 1.5), false}, {std::atan2(0.4, 1.5), std::hypot(0.4, 1.5), true}}) {
    reflex.take_scan(*one_return(at, angle, range));
    Vec3 sp_position(0.1, 0, 3), sp_velocity = flying;
    EXPECT_EQ(reflex.limit(at, flying, sp_position, sp_velocity), brakes) << angle << " " << range;
    if (!brakes) {
      EXPECT_EQ(sp_velocity, flying);
      continue;
    }
    EXPECT_LT(sp_velocity.norm(), 2.0);
    EXPECT_GT(sp_velocity.x(), 0.0);  // slower along the same direction
    EXPECT_EQ(sp_position, Vec3(0, 0, 3));
  }
  Reflex off = reflex_with([] { ReflexParams q; q.enabled = false; return q; }());
  off.take_scan(*one_return(at, 0.0, 1.0));
  Vec3 sp_position = at, sp_velocity = flying;
  EXPECT_FALSE(off.limit(at, flying, sp_position, sp_velocity));
}

// An obstacle 2 m ahead at 2 m/s: a vehicle that follows the reflex's
// setpoints after its reaction time and brakes at the stated deceleration
// stops with at least the stop gap (the robot radius) between its body and
// the obstacle.
TEST(Reflex, AVehicleBrakingAsStatedStopsWithTheGapToSpare) {
  ReflexParams p;
  p.stop_gap = p.robot_radius;
  Reflex reflex = reflex_with(p);
  const double obstacle_x = 2.0, dt = 0.02;
  Vec3 at(0, 0, 3), v(2, 0, 0);
  reflex.take_scan(*one_return(at, 0.0, obstacle_x));
  std::vector<double> commanded;  // the vehicle acts on a setpoint reaction_s later
  const int lag = static_cast<int>(std::lround(p.reaction_s / dt));
  for (int k = 0; k < 300; ++k) {
    Vec3 sp_position = at, sp_velocity(2, 0, 0);
    (void)reflex.limit(at, v, sp_position, sp_velocity);
    commanded.push_back(sp_velocity.x());
    const double target = k >= lag ? commanded[k - lag] : 2.0;
    const double change = std::clamp(target - v.x(), -p.decel * dt, p.decel * dt);
    at.x() += (v.x() + 0.5 * change) * dt;
    v.x() += change;
  }
  EXPECT_LT(v.x(), 0.05);
  EXPECT_GE(obstacle_x - at.x() - p.robot_radius, p.stop_gap - 0.02);
  EXPECT_EQ(reflex.stoppable_speed(0.0), 0.0);
  EXPECT_NEAR(reflex.stoppable_speed(2.0 * 0.1 + 4.0 / (2 * p.decel)), 2.0, 1e-9);
}

}  // namespace dqp
