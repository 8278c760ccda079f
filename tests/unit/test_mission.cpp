#include <gtest/gtest.h>

#include <cmath>

#include <dqp/mission/mission.hpp>
#include "test_helpers.hpp"

namespace dqp {

using test::make_map;

namespace {

// One beam from origin to `hit`, which returns there.
std::unique_ptr<Scan> one_beam(const Vec3& origin, const Vec3& hit) {
  auto s = std::make_unique<Scan>();
  s->origin = origin;
  s->range_max = 10.0;
  const Vec3 d = hit - origin;
  s->yaw = std::atan2(d.y(), d.x());
  s->beams = 1;
  s->ranges[0] = static_cast<float>(d.head<2>().norm());
  return s;
}

class StepClock final : public Clock {
 public:
  std::int64_t now_ns() const override { return t_ += 1000000; }  // every reading 1 ms later

 private:
  mutable std::int64_t t_ = 0;
};

// A planner set, work space and mission for one test.
struct MissionRig {
  std::unique_ptr<PlannerSet> planners = std::make_unique<PlannerSet>();
  std::unique_ptr<PlanOutput> work = std::make_unique<PlanOutput>();
  std::unique_ptr<Mission> mission = std::make_unique<Mission>();
  Status begin(GridMap& map, const char* planner, const Vec3& start, const Vec3& goal, const MissionParams& mp = {},
               const Clock* clock = nullptr) {
    PlannerSpec spec;
    if (!parse_planner(planner, spec)) return Status::kInvalidArgument;
    return mission->begin(map, planners->select(spec), planners->refiner, *work, {}, start, goal, mp, clock);
  }
};

}  // namespace

TEST(ScanIntegration, RaysClearFreeSpaceAndMarkReturns) {
  auto map = make_map(40, 40, 1, 0.5);
  map->fill(CellState::kUnknown);
  map->update_layers();
  auto s = std::make_unique<Scan>();
  s->origin = Vec3(5.1, 5.1, 3.2);
  s->range_max = 10.0;
  s->angle_min = 0.0;
  s->angle_increment = M_PI / 2;  // east, north, west, south
  s->beams = 4;
  s->ranges[0] = 3.0f;    // a wall 3 m east: return at x = 8.1
  s->ranges[1] = 10.0f;   // nothing within range to the north
  s->ranges[2] = 0.0f;    // dropout
  s->ranges[3] = 1.0f;    // return 1 m south
  const ScanUpdate u = integrate_scan(*map, *s);
  EXPECT_EQ(u.new_occupied, 2);
  auto state_at = [&](double x, double y) {
    CellCoord c;
    EXPECT_TRUE(map->world_to_cell({x, y, 0}, c));
    return map->state(map->index(c));
  };
  EXPECT_EQ(state_at(8.1, 5.1), CellState::kOccupied);
  EXPECT_EQ(state_at(7.6, 5.1), CellState::kFree);
  EXPECT_EQ(state_at(5.1, 4.1), CellState::kOccupied);
  EXPECT_EQ(state_at(5.1, 14.9), CellState::kFree);     // free to the range
  EXPECT_EQ(state_at(5.1, 15.6), CellState::kUnknown);  // beyond it (the cell holding 15.1 m was crossed)
  EXPECT_EQ(state_at(3.0, 5.1), CellState::kUnknown);   // the dropout saw nothing
  EXPECT_EQ(state_at(8.6, 5.1), CellState::kUnknown);   // behind the wall
  EXPECT_TRUE(map->layers_current());
  EXPECT_TRUE(map->forbidden(map->index({16, 10, 0})));  // inflation around the new return
}

// A beam through an obstacle in one scan does not erase it: it takes four
// scans that see through it (GridMap::kEvidence; tests/unit/test_evidence.cpp).
TEST(ScanIntegration, OneRayDoesNotEraseAnObstacle) {
  auto map = make_map(20, 20, 1, 0.5);
  map->set_state({10, 4, 0}, CellState::kOccupied);
  map->update_layers();
  const auto s = one_beam({1.2, 2.2, 0}, {9.0, 2.2, 0});  // passes through cell (10, 4)
  integrate_scan(*map, *s);
  EXPECT_EQ(map->state(map->index({10, 4, 0})), CellState::kOccupied);
}

namespace {

// A wall across the map at x = 10 with one 2 m door (y 4 to 6); start west, goal east.
std::unique_ptr<GridMap> walled_with_a_door() {
  auto map = make_map(40, 20, 1, 0.5);
  for (int y = 0; y < 20; ++y)
    if (y < 8 || y > 11) test::occupy(*map, 20, y);
  map->update_layers();
  return map;
}

// Scans of someone standing in the door (returns in it), or of the door empty
// again (beams through it), seen from `here`: one scan per beam direction.
void see_the_door(Mission& mission, const Vec3& here, bool someone_there) {
  for (double y : {4.3, 4.8, 5.3, 5.8}) {
    const Vec3 at(10.2, y, 0);
    auto s = one_beam(here, at);
    if (!someone_there) s->ranges[0] = 10.0f;  // no return: the beam passes the door to the range
    mission.on_scan(*s);
  }
}

}  // namespace

namespace {

constexpr double kDoorX = 6.0;  // where the vehicle is when it sees someone in the door

// The door mission begun with `wait`, flown to x = 6, where at t = 1.1 s it
// sees someone in the door: the plan that follows finds no path.
Mission& blocked_at_the_door(MissionRig& rig, GridMap& map, double wait) {
  MissionParams mp;
  mp.blocked_wait_s = wait;
  EXPECT_EQ(rig.begin(map, "astar", {1.0, 5.0, 0}, {19.0, 5.0, 0}, mp), Status::kOk);
  Mission& mission = *rig.mission;
  const Vec3 here(kDoorX, 5.0, 0);
  mission.update(1.0, here, Vec3::Zero());
  see_the_door(mission, here, true);
  mission.update(1.1, here, Vec3::Zero());
  return mission;
}

}  // namespace

TEST(Mission, HoldsWhileSomeoneBlocksTheOnlyPassageAndGoesOnWhenItIsFree) {
  auto map = walled_with_a_door();
  MissionRig rig;
  Mission& mission = blocked_at_the_door(rig, *map, 10.0);
  EXPECT_EQ(mission.state(), MissionState::kFlying);  // holding, not failed
  EXPECT_FALSE(mission.last_plan_event().ok);
  const int plans_while_blocked = mission.plans();
  // Four scans of the empty door free it: the next update plans through it.
  const Vec3 here(kDoorX, 5.0, 0);
  for (int k = 0; k < 4; ++k) see_the_door(mission, here, false);
  mission.update(1.5, here, Vec3::Zero());
  EXPECT_GT(mission.plans(), plans_while_blocked);
  EXPECT_TRUE(mission.last_plan_event().ok);
  EXPECT_EQ(mission.state(), MissionState::kFlying);
  bool through_the_door = false;
  for (std::size_t k = 0; k < mission.trajectory().size(); ++k) {
    const Vec3& p = mission.trajectory()[k].position;
    through_the_door |= std::fabs(p.x() - 10.25) < 0.3 && p.y() > 4.0 && p.y() < 6.0;
  }
  EXPECT_TRUE(through_the_door);
}

TEST(Mission, FailsWhenThePassageStaysBlockedForTheWholeWait) {
  auto map = walled_with_a_door();
  MissionRig rig;
  Mission& mission = blocked_at_the_door(rig, *map, 2.0);
  const Vec3 here(kDoorX, 5.0, 0);
  double t = 1.2;
  for (; t < 4.0 && mission.state() == MissionState::kFlying; t += 0.1) {
    see_the_door(mission, here, true);
    mission.update(t, here, Vec3::Zero());
  }
  EXPECT_EQ(mission.state(), MissionState::kFailed);
  EXPECT_GE(t, 3.0);  // not before the 2 s wait from the first failed plan at 1.1 s
  // With no wait the same blockage fails the mission at once.
  auto map2 = walled_with_a_door();
  MissionRig rig2;
  EXPECT_EQ(blocked_at_the_door(rig2, *map2, 0.0).state(), MissionState::kFailed);
}

TEST(Mission, ReplansExactlyWhenANewObstacleBlocksTheRemainingPath) {
  auto map = make_map(40, 20, 1, 0.5);  // 20 m x 10 m, all free
  map->update_layers();
  MissionRig rig;
  auto& mission = rig.mission;
  StepClock clock;
  const Vec3 start{1.0, 5.0, 0}, goal{19.0, 5.0, 0};
  ASSERT_EQ(rig.begin(*map, "astar", start, goal, {}, &clock), Status::kOk);
  EXPECT_EQ(mission->plans(), 1);
  EXPECT_GT(mission->plan_ms_max(), 0.0);
  Vec3 here = start;
  mission->update(0.1, here, Vec3::Zero());
  // An obstacle well off the path: no replan.
  mission->on_scan(*one_beam(here, {10.0, 8.5, 0}));
  mission->update(0.2, here, Vec3::Zero());
  EXPECT_EQ(mission->plans(), 1);
  // Fly to x = 8, then an obstacle behind the vehicle, on the part already flown: no replan.
  for (double x = 1.5; x <= 8.0 + 1e-9; x += 0.5) mission->update(0.2 + x / 100.0, here = Vec3(x, 5.0, 0), Vec3::Zero());
  mission->on_scan(*one_beam(here, {3.0, 5.0, 0}));
  mission->update(0.4, here, Vec3::Zero());
  EXPECT_EQ(mission->plans(), 1);
  // An obstacle on the path ahead: exactly one replan, and the new trajectory avoids it.
  mission->on_scan(*one_beam(here, {13.0, 5.0, 0}));
  mission->update(0.5, here, Vec3::Zero());
  EXPECT_EQ(mission->plans(), 2);
  EXPECT_EQ(mission->replans(), 1);
  for (std::size_t k = 1; k < mission->trajectory().size(); ++k)
    ASSERT_TRUE(map->segment_clear(mission->trajectory()[k - 1].position, mission->trajectory()[k].position, 0.4));
  mission->update(0.6, here, Vec3::Zero());
  EXPECT_EQ(mission->plans(), 2);  // and not again while nothing new is seen
  EXPECT_EQ(mission->state(), MissionState::kFlying);
}

// The replan trigger counts obstacle points, not cells: a return inside a
// cell that is already occupied adds geometry (its sub-cell) that can block a
// path the cell's earlier returns left clear.
TEST(Mission, MoreOfAnObstacleInAnOccupiedCellReplansWhenItBlocksThePath) {
  auto map = make_map(40, 20, 1, 0.5);  // 20 m x 10 m, all free
  map->update_layers();
  MissionRig rig;
  auto& mission = rig.mission;
  const Vec3 start{1.0, 5.0, 0}, goal{19.0, 5.0, 0};
  ASSERT_EQ(rig.begin(*map, "astar", start, goal), Status::kOk);
  const Vec3 here{8.0, 5.0, 0};
  mission->update(0.1, here, Vec3::Zero());
  // Where the trajectory crosses x = 13.2, and the cell 0.3 m beside it.
  double y_path = 0.0;
  for (const TrajectorySample& s : mission->trajectory())
    if (s.position.x() <= 13.2) y_path = s.position.y();
  const double radius = map->safety().robot_radius;
  const double near_y = y_path + 0.3;
  const double cell_top = std::ceil(near_y / 0.5) * 0.5;
  const double far_y = cell_top - 0.02;  // the same cell, its far edge
  ASSERT_GT(far_y - y_path, radius + 0.03) << "the first return must leave the path clear";
  // The first return occupies the cell, away from the path: no replan.
  const ScanUpdate first = mission->on_scan(*one_beam(here, {13.2, far_y, 0}));
  ASSERT_EQ(first.new_occupied, 1);
  mission->update(0.2, here, Vec3::Zero());
  ASSERT_EQ(mission->plans(), 1);
  // A second return in the same cell, within the robot radius of the path.
  const ScanUpdate second = mission->on_scan(*one_beam(here, {13.2, near_y, 0}));
  ASSERT_EQ(second.new_occupied, 0);
  ASSERT_GT(second.new_obstacle_points, 0);
  mission->update(0.3, here, Vec3::Zero());
  EXPECT_EQ(mission->plans(), 2);
  EXPECT_EQ(mission->replans(), 1);
}

// The path check spends half the margin: a LIDAR return that is inside the
// planning radius (robot + margin) but not inside robot + margin / 2 is the
// noise of a wall already seen, not a reason to replan; one nearer is.
TEST(Mission, AReturnWithinTheMarginReplansOnlyOnceItIsWithinHalfOfIt) {
  auto map = make_map(40, 20, 1, 0.5, 0.55);  // planned at 0.4 m + a 0.15 m margin
  map->update_layers();
  MissionRig rig;
  auto& mission = rig.mission;
  MissionParams mp;
  mp.tight_radius = 0.4;
  const Vec3 start{1.0, 5.0, 0}, goal{19.0, 5.0, 0};
  ASSERT_EQ(rig.begin(*map, "astar", start, goal, mp), Status::kOk);
  ASSERT_EQ(mission->plans(), 1);
  auto y_at = [&](double x) {  // where the trajectory crosses x
    const Trajectory& t = mission->trajectory();
    for (std::size_t k = 1; k < t.size(); ++k)
      if (t[k].position.x() >= x) return t[k].position.y();
    return 0.0;
  };
  const Vec3 here = start, sensor{6.0, 5.0, 0};  // the returns come from a sensor within range
  mission->update(0.1, here, Vec3::Zero());
  // 0.53 m from the trajectory, its sub-cell at least 0.49 m: within 0.55, beyond 0.475.
  mission->on_scan(*one_beam(sensor, {10.0, y_at(10.0) + 0.53, 0}));
  mission->update(0.2, here, Vec3::Zero());
  EXPECT_EQ(mission->plans(), 1);
  mission->on_scan(*one_beam(sensor, {12.0, y_at(12.0) + 0.43, 0}));
  mission->update(0.3, here, Vec3::Zero());
  EXPECT_EQ(mission->plans(), 2);
  for (std::size_t k = 1; k < mission->trajectory().size(); ++k)
    ASSERT_TRUE(map->segment_clear(mission->trajectory()[k - 1].position, mission->trajectory()[k].position, 0.55));
}

// A pocket: a wall along y = 6.5 m (known from the start) and, seen only once
// the vehicle is inside, its closed end at x = 13 m. The goal lies beyond, so
// the replan turns the vehicle round.
struct Pocket {
  std::unique_ptr<GridMap> map = make_map(40, 20, 1, 0.5);  // 20 m x 10 m
  Pocket() {
    for (int x = 6; x <= 26; ++x) test::occupy(*map, x, 13);
    map->update_layers();
  }
  void see_the_end(Mission& mission, const Vec3& from) {
    for (int y = 0; y <= 13; ++y) mission.on_scan(*one_beam(from, {13.25, 0.5 * y + 0.25, 0}));
  }
};

TEST(Mission, AReplanAtSpeedStartsWhereTheVehicleCanStopOnItsTrajectory) {
  Pocket pocket;
  MissionRig rig;
  auto& mission = rig.mission;
  const MissionParams mp;
  ASSERT_EQ(rig.begin(*pocket.map, "astar", {1, 5, 0}, {19, 5, 0}, mp), Status::kOk);
  Vec3 here;
  for (double x = 1.5; x <= 8.0 + 1e-9; x += 0.5) mission->update(x / 2.0, here = Vec3(x, 5.0, 0), {2, 0, 0});
  pocket.see_the_end(*mission, here);
  mission->update(4.1, here, {2, 0, 0});
  ASSERT_EQ(mission->replans(), 1);
  // Braking from 2 m/s at brake_decel, plus the setpoint lead, along the old trajectory.
  const double stop = 2.0 * 2.0 / (2.0 * mp.brake_decel) + mp.lookahead_m;
  const Vec3 from = mission->last_plan_event().from;
  EXPECT_NEAR(from.x(), here.x() + stop, 0.12);
  EXPECT_NEAR(from.y(), 5.0, 0.05);
  // The trajectory the vehicle flies is the old one up to there, then the new
  // one, which heads back west: and all of it is clear.
  const Trajectory& t = mission->trajectory();
  std::size_t join = 0;
  while (join + 1 < t.size() && (t[join].position - from).norm() > 1e-9) ++join;
  ASSERT_LT(join + 1, t.size());
  for (std::size_t k = 0; k < join; ++k) EXPECT_NEAR(t[k].position.y(), 5.0, 1e-6);
  EXPECT_LT(std::cos(t[join + 1].heading), 0.0);
  for (std::size_t k = 1; k < t.size(); ++k)
    ASSERT_TRUE(pocket.map->segment_clear(t[k - 1].position, t[k].position, 0.4)) << k;
  // Flying into the turn, the speed governor slows the vehicle to about walking pace.
  Setpoint sp;
  for (std::size_t k = 0; k + 1 < join; ++k) sp = mission->update(4.2 + 0.01 * k, t[k].position, sp.velocity);
  EXPECT_LT(sp.velocity.norm(), 1.0);
  EXPECT_EQ(mission->replans(), 1);
}

TEST(Mission, WhileAReplanRunsTheVehicleBrakesWhereTheNewTrajectoryJoins) {
  Pocket pocket;
  MissionRig rig;
  auto& mission = rig.mission;
  StepClock clock;  // every plan takes a few milliseconds
  MissionParams mp;
  mp.charge_plan_time = true;
  ASSERT_EQ(rig.begin(*pocket.map, "astar", {1, 5, 0}, {19, 5, 0}, mp, &clock), Status::kOk);
  Vec3 here;
  for (double x = 1.5; x <= 8.0 + 1e-9; x += 0.5) mission->update(x / 2.0, here = Vec3(x, 5.0, 0), {2, 0, 0});
  pocket.see_the_end(*mission, here);
  const Setpoint sp = mission->update(4.1, here, {2, 0, 0});
  ASSERT_EQ(mission->replans(), 1);
  // Not adopted yet: the old trajectory ends where the new one will start,
  // so the vehicle is already braking for it instead of flying on into the pocket.
  const Vec3 from = mission->last_plan_event().from;
  EXPECT_NEAR((mission->trajectory()[mission->flyable_end() - 1].position - from).norm(), 0.0, 1e-9);
  EXPECT_LT(sp.velocity.norm(), 2.0);
  const double plan_s = mission->last_plan_event().plan_ms * 1e-3;
  mission->update(4.1 + plan_s + 1e-6, here, sp.velocity);
  EXPECT_GT(mission->trajectory()[mission->flyable_end() - 1].position.x(), 18.0);  // the new trajectory, to the goal
}

TEST(Mission, SetpointsStayOnTheTrajectoryAndSlowForUnseenSpace) {
  auto map = make_map(40, 20, 1, 0.5);
  for (int x = 24; x < 40; ++x)
    for (int y = 0; y < 20; ++y) map->set_state({x, y, 0}, CellState::kUnknown);  // x >= 12 m unseen
  map->update_layers();
  MissionRig rig;
  auto& mission = rig.mission;
  MissionParams mp;
  mp.cruise_speed = 3.0;
  ASSERT_EQ(rig.begin(*map, "astar", {1, 5, 0}, {19, 5, 0}, mp), Status::kOk);
  const Setpoint far = mission->update(0.0, {2.0, 5.0, 0}, Vec3::Zero());
  EXPECT_NEAR(far.velocity.norm(), 3.0, 1e-6);       // 10 m of seen space ahead: cruise
  EXPECT_NEAR(far.position.z(), mp.flight_height, 1e-12);
  Setpoint near;
  for (double x = 2.0; x <= 11.0 + 1e-9; x += 0.5) near = mission->update(x / 10.0, {x, 5.0, 0}, Vec3::Zero());  // fly there
  // About a metre before the unknown: no faster than stopping there allows.
  EXPECT_LT(near.velocity.norm(), std::sqrt(2.0 * mp.max_decel * 1.2));
  EXPECT_GT(near.velocity.norm(), mp.min_speed);
  EXPECT_NEAR((near.position - Vec3(11.1, 5.0, mp.flight_height)).norm(), 0.0, 0.15);
  for (double x = 11.5; x <= 18.5 + 1e-9; x += 0.5) mission->update(1.0 + x / 10.0, {x, 5.0, 0}, Vec3::Zero());
  EXPECT_EQ(mission->state(), MissionState::kFlying);
  mission->update(3.0, {18.9, 5.0, 0}, Vec3::Zero());
  EXPECT_EQ(mission->state(), MissionState::kReached);
}

TEST(Mission, AWalledOffGoalFailsWithAReason) {
  auto map = make_map(30, 30, 1, 0.5);
  test::wall_box(*map, 18, 26);
  MissionRig rig;
  auto& mission = rig.mission;
  rig.planners->q.params() = QParams::recommended();
  MissionParams at_once;
  at_once.blocked_wait_s = 0.0;  // the default holds for the map to open a way first (below)
  EXPECT_EQ(rig.begin(*map, "dynamic-q", {2, 2, 0}, {11, 11, 0}, at_once), Status::kNoPath);
  EXPECT_EQ(mission->state(), MissionState::kFailed);
  EXPECT_NE(std::string(mission->failure_reason()).find("no path"), std::string::npos);
  EXPECT_EQ(mission->plans(), MissionParams{}.max_plan_attempts);
  // With --blocked-wait the first plan's failure holds at the start, and
  // fails once the wait is over.
  (void)rig.begin(*map, "dynamic-q", {2, 2, 0}, {11, 11, 0});
  EXPECT_EQ(mission->state(), MissionState::kFlying);
  const double wait = MissionParams{}.blocked_wait_s;
  for (double t = 0.0; t <= wait + 1.0 && mission->state() == MissionState::kFlying; t += 0.5)
    (void)mission->update(t, {2, 2, 0}, Vec3::Zero());
  EXPECT_EQ(mission->state(), MissionState::kFailed);
}

// The reflex let the vehicle go 1.2 m beside its trajectory: a replan asked
// for from the vehicle starts where it is, not back on the old trajectory
// (where a plain replan starts: its controller would pull it there straight).
TEST(Mission, AReplanAskedForFromTheVehicleStartsWhereItIs) {
  auto map = make_map(40, 20, 1, 0.5);
  MissionRig rig;
  ASSERT_EQ(rig.begin(*map, "astar", {1, 5, 0}, {19, 5, 0}), Status::kOk);
  Mission& mission = *rig.mission;
  mission.update(0.5, {2, 5, 0}, Vec3::Zero());
  const Vec3 aside(3, 6.2, 0);
  mission.request_replan();
  mission.update(1.0, aside, Vec3::Zero());
  ASSERT_EQ(mission.replans(), 1);
  EXPECT_NEAR(mission.last_plan_event().from.y(), 5.0, 0.05);  // back on the trajectory
  mission.request_replan(true);
  mission.update(1.5, aside, Vec3::Zero());
  ASSERT_EQ(mission.replans(), 2);
  EXPECT_NEAR(mission.last_plan_event().from.x(), aside.x(), 1e-9);
  EXPECT_NEAR(mission.last_plan_event().from.y(), aside.y(), 1e-9);
  EXPECT_NEAR(mission.trajectory()[0].position.y(), aside.y(), 1e-6);
  mission.request_replan();  // asked for once: the next plain replan is plain again
  mission.update(2.0, aside, Vec3::Zero());
  EXPECT_NEAR(mission.last_plan_event().from.y(), 6.2, 0.05);  // the trajectory now starts here
}

}  // namespace dqp
