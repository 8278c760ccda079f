// The node's reflex (core/node/reflex.hpp): braking for what the latest scan
// shows along the commanded velocity.
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <memory>

#include <dqp/node/reflex.hpp>
#include "test_helpers.hpp"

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

struct Disc {
  Vec3 centre;
  double radius;
};

// A 360-beam scan from `origin` at time t of a 20 m square room (walls on
// its edges) and the discs in it.
std::unique_ptr<Scan> room_scan(const Vec3& origin, double t, std::initializer_list<Disc> discs) {
  auto scan = std::make_unique<Scan>();
  scan->origin = origin;
  scan->stamp_s = t;
  scan->beams = 360;
  scan->angle_min = -M_PI;
  scan->angle_increment = 2 * M_PI / 360;
  scan->range_max = 30.0;
  for (int i = 0; i < 360; ++i) {
    const double a = -M_PI + i * scan->angle_increment, c = std::cos(a), s = std::sin(a);
    double r = 1e9;
    for (const double wall : {0.0, 20.0}) {
      if (std::fabs(c) > 1e-9 && (wall - origin.x()) / c > 0) r = std::min(r, (wall - origin.x()) / c);
      if (std::fabs(s) > 1e-9 && (wall - origin.y()) / s > 0) r = std::min(r, (wall - origin.y()) / s);
    }
    for (const Disc& disc : discs) {
      const double rx = origin.x() - disc.centre.x(), ry = origin.y() - disc.centre.y();
      const double b = rx * c + ry * s, k = rx * rx + ry * ry - disc.radius * disc.radius, d = b * b - k;
      if (d >= 0 && -b - std::sqrt(d) > 0) r = std::min(r, -b - std::sqrt(d));
    }
    scan->ranges[i] = static_cast<float>(r);
  }
  return scan;
}

// The room with one disc of radius `disc_r` at `disc` (none when 0).
std::unique_ptr<Scan> room_scan(const Vec3& origin, double t, const Vec3& disc, double disc_r) {
  if (disc_r <= 0) return room_scan(origin, t, {});
  return room_scan(origin, t, {Disc{disc, disc_r}});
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
                                             {0.0, 6.0, false}, {std::atan2(0.5, 1.5), std::hypot(0.5, 1.5), false}, {std::atan2(0.3, 1.5), std::hypot(0.3, 1.5), true}}) {
    reflex.take_scan(*one_return(at, angle, range));
    Vec3 sp_position(0.1, 0, 3), sp_velocity = flying;
    EXPECT_EQ(reflex.limit(at, flying, ReflexPath{}, sp_position, sp_velocity),
              brakes ? ReflexAction::kBrake : ReflexAction::kNone) << angle << " " << range;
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
  EXPECT_EQ(off.limit(at, flying, ReflexPath{}, sp_position, sp_velocity), ReflexAction::kNone);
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
  const int lag = static_cast<int>(std::lround(0.1 / dt));  // the controller's lag; the reflex allows a period more
  for (int k = 0; k < 300; ++k) {
    Vec3 sp_position = at, sp_velocity(2, 0, 0);
    (void)reflex.limit(at, v, ReflexPath{}, sp_position, sp_velocity);
    commanded.push_back(sp_velocity.x());
    const double target = k >= lag ? commanded[k - lag] : 2.0;
    const double change = std::clamp(target - v.x(), -p.decel * dt, p.decel * dt);
    at.x() += (v.x() + 0.5 * change) * dt;
    v.x() += change;
  }
  EXPECT_LT(v.x(), 0.05);
  EXPECT_GE(obstacle_x - at.x() - p.robot_radius, p.stop_gap - 0.02);
  EXPECT_EQ(reflex.stoppable_speed(0.0), 0.0);
  EXPECT_NEAR(reflex.stoppable_speed(2.0 * p.reaction_s + 4.0 / (2 * p.decel)), 2.0, 1e-9);
}

// A walker crossing seen free space is followed with its velocity; the
// room's walls and a post standing in it are not moving objects.
TEST(MovingObjects, AWalkerInSeenFreeSpaceMovesAndWallsAndPostsDoNot) {
  auto map = test::make_map(40, 40, 1, 0.5);  // 20 m square, all seen free
  ASSERT_NE(map, nullptr);
  MovingObjects objects;
  const Vec3 sensor(10, 4, 3);
  for (int k = 0; k < 10; ++k) {
    const double t = 0.1 * k;
    objects.update(*room_scan(sensor, t, Vec3(6 + 1.4 * t, 10, 3), 0.3), map.get());
  }
  int moving = 0;
  for (int i = 0; i < objects.count(); ++i) {
    if (!objects[i].moving) continue;
    ++moving;
    EXPECT_NEAR(objects[i].velocity.x(), 1.4, 0.2);
    EXPECT_NEAR(objects[i].velocity.y(), 0.0, 0.4);  // the centre is guessed behind the visible arc
    EXPECT_NEAR(objects[i].position.x(), 6 + 1.4 * 0.9, 0.3);
    EXPECT_NEAR(objects[i].position.y(), 10, 0.3);
  }
  EXPECT_EQ(moving, 1);
  // A post in cells the map holds occupied, passed by a moving sensor.
  test::occupy(*map, 20, 20);
  MovingObjects still;
  for (int k = 0; k < 10; ++k)
    still.update(*room_scan(Vec3(4 + 0.2 * k, 6, 3), 0.1 * k, Vec3(10.25, 10.25, 3), 0.2), map.get());
  for (int i = 0; i < still.count(); ++i) EXPECT_FALSE(still[i].moving) << still[i].position.transpose();
  MovingObjects blind;  // without a map nothing counts as moving
  for (int k = 0; k < 10; ++k) blind.update(*room_scan(sensor, 0.1 * k, Vec3(6 + 0.14 * k, 10, 3), 0.3), nullptr);
  for (int i = 0; i < blind.count(); ++i) EXPECT_FALSE(blind[i].moving);
}

// Flying north at 2 m/s with a walker coming from the west across its way:
// the reflex stops the vehicle; with the walker going away it does not.
TEST(Reflex, YieldsToAWalkerAboutToCrossAndNotToOneLeaving) {
  auto map = test::make_map(40, 40, 1, 0.5);
  for (const double heading : {1.0, -1.0}) {
    Reflex reflex = reflex_with(ReflexParams{});
    const Vec3 at(10, 6, 3), flying(0, 2, 0);
    // Walker at y = 8.5 walking east (toward x = 10) or west (away), 1.4 m/s.
    for (int k = 0; k < 6; ++k) {
      const double t = 0.1 * k;
      reflex.take_scan(*room_scan(at, t, Vec3(8.0 + heading * 1.4 * t, 8.5, 3), 0.3), map.get());
    }
    Vec3 sp_position(10, 6.1, 3), sp_velocity = flying;
    const ReflexAction action = reflex.limit(at, flying, ReflexPath{}, sp_position, sp_velocity);
    EXPECT_EQ(action, heading > 0 ? ReflexAction::kYield : ReflexAction::kNone) << "walker heading " << heading;
    if (heading > 0) EXPECT_LT(sp_velocity.y(), 0.1);
  }
}

// Two trunks 1.1 m apart in space the map holds free (first seen: nothing
// returned there before), passed by a vehicle at 2 m/s: the far one's
// estimated centre wanders as the near one hides its arc and lets it go,
// but it never counts as moving.
TEST(MovingObjects, ATrunkPassedAtSpeedNeverCountsAsMoving) {
  auto map = test::make_map(40, 40, 1, 0.5);
  MovingObjects objects;
  const Vec3 trunk(10, 8, 3), behind(9.0, 7.7, 3);  // the nearer trunk hides part of this one, then less
  int tracked = 0;
  for (int k = 0; k < 25; ++k) {
    objects.update(*room_scan(Vec3(7 + 0.2 * k, 6.6, 3), 0.1 * k, {Disc{trunk, 0.5}, Disc{behind, 0.5}}), map.get());
    for (int i = 0; i < objects.count(); ++i) {
      if ((objects[i].position - trunk).head<2>().norm() > 1.0) continue;
      tracked = std::max(tracked, objects[i].hits);
      EXPECT_FALSE(objects[i].moving) << "scan " << k << " at " << objects[i].position.transpose() << " v "
                                      << objects[i].velocity.transpose();
    }
  }
  EXPECT_GE(tracked, 20);  // followed all along, and still
}

// A walker comes up behind the vehicle on its own line at 1.4 m/s: it gets
// out of the way, to the side the scan shows room on.
TEST(Reflex, GetsOutOfTheWayOfAWalkerComingStraightAtItToTheFreeSide) {
  auto map = test::make_map(40, 40, 1, 0.5);
  for (const double wall_side : {1.0, -1.0}) {
    Reflex reflex = reflex_with(ReflexParams{});
    // 0.9 m from the room's north (or south) wall, the walker coming from the west.
    const Vec3 at(10, wall_side > 0 ? 19.1 : 0.9, 3);
    for (int k = 0; k < 6; ++k) {
      const double t = 0.1 * k;
      reflex.take_scan(*room_scan(at, t, Vec3(6.0 + 1.4 * t, at.y(), 3), 0.3), map.get());
    }
    const Vec3 still = Vec3::Zero();
    Vec3 sp_position = at, sp_velocity(0.5, 0, 0);  // the trajectory asks to go on east, slower than the walker
    ASSERT_EQ(reflex.limit(at, still, ReflexPath{}, sp_position, sp_velocity), ReflexAction::kYield);
    EXPECT_LT(sp_velocity.y() * wall_side, -0.3) << "away from the wall: " << sp_velocity.transpose();
    EXPECT_GE(sp_velocity.x(), -0.05) << "never toward the walker";
    // Kept up, that velocity lets the walker pass: at 1.4 m/s on its line
    // it is at least the two radii away all the way.
    double nearest = 1e9;
    for (double t = 0.0; t <= 3.0; t += 0.05) {
      const Vec3 walker(6.0 + 1.4 * (0.5 + t), at.y(), 3);
      nearest = std::min(nearest, (at + sp_velocity * t - walker).head<2>().norm());
    }
    EXPECT_GT(nearest, 0.4 + 0.3) << "wall side " << wall_side;
  }
}

}  // namespace dqp
