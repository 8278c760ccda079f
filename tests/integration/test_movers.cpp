// Moving obstacles in the simulator (sim_host/sim/movers.hpp), the world
// files that describe them, and flights among them: a walker in a doorway,
// a box that appears in front of the UAV (the node's reflex).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include <dqp/host/input_error.hpp>
#include <dqp/sim/world.hpp>
#include "support.hpp"

namespace dqp::sim {

namespace {

const std::string kSim = DQP_SIM_BINARY;

Mover walker(MoverPathMode mode) {
  Mover m;
  m.path = {Vec2(0, 0), Vec2(4, 0), Vec2(4, 3)};  // 7 m
  m.mode = mode;
  m.speed = 1.0;
  m.start_s = 1.0;
  return m;
}

void expect_at(const Mover& m, double t, double x, double y) {
  const Vec2 c = m.pose_at(t).centre;
  EXPECT_NEAR(c.x(), x, 1e-9) << "t = " << t;
  EXPECT_NEAR(c.y(), y, 1e-9) << "t = " << t;
}

std::string refusal(const std::string& json) {
  try {
    (void)parse_world_json(json, "w.json");
  } catch (const host::InputError& e) {
    return e.what();
  }
  return "";
}

// One flight's report and trace rows (t, x, y, vx).
struct Flown {
  int exit_code = -1;
  nlohmann::json report;
  std::vector<std::array<double, 4>> rows;
};

Flown fly(const std::string& tag, const std::string& world_json, const std::string& options) {
  const auto dir = test::temp_dir(tag);
  test::write_file(dir / "world.json", world_json);
  const auto r = test::run(kSim + " fly --quiet --world " + (dir / "world.json").string() + " --report " +
                           (dir / "r.json").string() + " --trace " + (dir / "t.csv").string() + " " + options);
  Flown f;
  f.exit_code = r.exit_code;
  EXPECT_NE(r.exit_code, 2) << r.err;
  f.report = nlohmann::json::parse(test::read_file(dir / "r.json"));
  std::istringstream trace(test::read_file(dir / "t.csv"));
  std::string line;
  std::getline(trace, line);
  while (std::getline(trace, line)) {
    std::array<double, 8> v{};
    std::istringstream cells(line);
    for (double& x : v) {
      cells >> x;
      cells.ignore(1);
    }
    f.rows.push_back({v[0], v[1], v[2], v[4]});
  }
  return f;
}

}  // namespace

TEST(Movers, WalkTheirPathsInEachMode) {
  const Mover loop = walker(MoverPathMode::kLoop), bounce = walker(MoverPathMode::kBounce), once = walker(MoverPathMode::kOnce);
  for (const Mover* m : {&loop, &bounce, &once}) {
    expect_at(*m, 0.0, 0, 0);  // stands on its first waypoint until it starts
    expect_at(*m, 3.0, 2, 0);
    expect_at(*m, 6.0, 4, 1);
    EXPECT_NEAR(m->pose_at(3.0).velocity.x(), 1.0, 1e-9);
  }
  expect_at(loop, 10.0, 4.0 - 1.6, 3.0 - 1.2);  // 9 m: 2 m down the closing 5 m leg back to the start
  expect_at(bounce, 10.0, 4.0, 1.0);            // 9 m: 2 m back down the last leg
  expect_at(once, 10.0, 4.0, 3.0);              // at the end, and stands there
  EXPECT_EQ(once.pose_at(10.0).velocity.norm(), 0.0);
  Mover stops = loop;
  stops.stop_s = 3.0;
  expect_at(stops, 20.0, 2, 0);
  EXPECT_EQ(stops.pose_at(20.0).velocity.norm(), 0.0);
}

TEST(Movers, RaysAndDistancesMeetTheirOutlines) {
  Mover disc;
  disc.radius = 0.5;
  disc.path = {Vec2(5, 0)};
  Mover box = disc;
  box.shape = MoverShape::kBox;
  box.half_size = Vec2(1.0, 2.0);
  const MoverPose d = disc.pose_at(0), b = box.pose_at(0);
  EXPECT_NEAR(d.ray(Vec2(0, 0), Vec2(1, 0)), 4.5, 1e-9);
  EXPECT_NEAR(b.ray(Vec2(0, 0), Vec2(1, 0)), 4.0, 1e-9);
  EXPECT_NEAR(b.ray(Vec2(5, -5), Vec2(0, 1)), 3.0, 1e-9);
  EXPECT_TRUE(std::isinf(d.ray(Vec2(0, 0), Vec2(-1, 0))));  // behind
  EXPECT_TRUE(std::isinf(d.ray(Vec2(0, 1), Vec2(1, 0))));   // passes by
  EXPECT_NEAR(d.distance(Vec2(5, 2)), 1.5, 1e-9);
  EXPECT_NEAR(b.distance(Vec2(5, 3)), 1.0, 1e-9);
  EXPECT_NEAR(b.distance(Vec2(7, 3)), std::sqrt(2.0), 1e-9);
  EXPECT_LT(b.distance(Vec2(5, 0)), 0.0);
  EXPECT_NEAR(movers_ray({d, b}, Vec2(0, 0), 0.0, 10.0), 4.0, 1e-9);
  EXPECT_NEAR(movers_ray({d, b}, Vec2(0, 0), M_PI, 10.0), 10.0, 1e-9);
}

TEST(Movers, WorldFilesDescribeThemAndBadOnesAreRefused) {
  const World w = parse_world_json(R"({"size": [10, 10], "movers": [
      {"kind": "cart", "shape": "box", "size": [1, 2], "path": [[1, 1], [8, 1]], "mode": "bounce", "speed": 2, "start": 3, "stop": 9},
      {"path": [[5, 5]]}]})", "w.json");
  ASSERT_EQ(w.movers.size(), 2u);
  EXPECT_EQ(w.movers[0].kind, "cart");
  EXPECT_EQ(w.movers[0].shape, MoverShape::kBox);
  EXPECT_EQ(w.movers[0].half_size, Vec2(0.5, 1.0));
  EXPECT_EQ(w.movers[0].mode, MoverPathMode::kBounce);
  EXPECT_EQ(w.movers[0].stop_s, 9.0);
  EXPECT_EQ(w.movers[1].shape, MoverShape::kDisc);
  const std::string size = R"({"size": [10, 10], "movers": [)";
  EXPECT_NE(refusal(size + R"({"path": [[1, 1]], "colour": 3}]})").find("movers[0].colour' is not a mover field"), std::string::npos);
  EXPECT_NE(refusal(size + R"({"path": [[1, 1]], "shape": "star"}]})").find("must be one of disc, box"), std::string::npos);
  EXPECT_NE(refusal(size + R"({"path": [[1, 1]], "shape": "box"}]})").find("a box needs 'size'"), std::string::npos);
  EXPECT_NE(refusal(size + R"({"path": []}]})").find("movers[0].path"), std::string::npos);
  EXPECT_NE(refusal(size + R"({"path": [[1, 1]], "speed": -1}]})").find("movers[0].speed"), std::string::npos);
  EXPECT_NE(refusal(size + R"({"path": [[1, 1]], "start": 5, "stop": 2}]})").find("before its start"), std::string::npos);
  EXPECT_NE(refusal(R"({"base": "atlantis"})").find("no built-in world 'atlantis'"), std::string::npos);
}

TEST(Movers, TheBuiltInMoverWorldsExtendThePaperWorldsWithTracksClearOfThem) {
  for (const auto& [name, base, count] : {std::tuple{"indoor-people", "indoor", 5u}, {"outdoor-drones", "outdoor", 6u}}) {
    const MapSource moving = load_map_source(name), still = load_map_source(base);
    EXPECT_EQ(moving.movers.size(), count) << name;
    EXPECT_TRUE(still.movers.empty());
    EXPECT_EQ(moving.start, still.start);
    EXPECT_EQ(moving.goal, still.goal);
    int differing = 0;
    for (int y = 0; y < still.truth.height(); ++y)
      for (int x = 0; x < still.truth.width(); ++x) differing += moving.truth.at(x, y) != still.truth.at(x, y);
    EXPECT_EQ(differing, 0) << name << ": the base's walls and trees, and nothing else";
    for (const Mover& m : moving.movers) EXPECT_TRUE(track_is_clear(moving.truth, m, 0.05)) << name << " " << m.kind;
  }
}

TEST(Movers, RandomMoversArePlacedBySeedClearOfTheWorldStartAndGoal) {
  const MapSource indoor = load_map_source("indoor");
  const Vec2 start(2, 2), goal(25, 18);
  const auto a = random_movers(indoor.truth, 12, 1.4, 7, start, goal, 2.0);
  const auto b = random_movers(indoor.truth, 12, 1.4, 7, start, goal, 2.0);
  const auto c = random_movers(indoor.truth, 12, 1.4, 8, start, goal, 2.0);
  ASSERT_EQ(a.size(), 12u);
  EXPECT_EQ(a[5].path[1], b[5].path[1]);
  EXPECT_NE(a[5].path[1], c[5].path[1]);
  for (const Mover& m : a) {
    EXPECT_TRUE(track_is_clear(indoor.truth, m, 0.05));
    for (const Vec2& p : m.track(0.1)) {
      EXPECT_GE((p - start).norm(), 2.0);
      EXPECT_GE((p - goal).norm(), 2.0);
    }
  }
  EXPECT_THROW((void)random_movers(indoor.truth, 1, 1.4, 7, start, goal, 100.0), host::InputError);
}

// The only doorway is taken by a walker until t = 5 s: the UAV holds, and
// goes through once the scans have seen it free.
TEST(Fly, AWalkerInTheOnlyDoorwayIsWaitedForThenPassed) {
  const std::string world = R"({"size": [20, 10], "border": true, "walls": [[10, 0, 10, 4], [10, 6, 10, 10]],
      "start": [2, 5], "goal": [18, 5],
      "movers": [{"kind": "walker", "radius": 0.3, "speed": 1.4, "mode": "once", "path": [[10, 5], [13, 8.5]], "start": 5}]})";
  for (const char* planner : {"dynamic-q", "astar"}) {
    const Flown f = fly(std::string("doorway-") + planner, world, std::string("--planner ") + planner);
    EXPECT_EQ(f.exit_code, 0) << planner << ": " << f.report["end_reason"];
    EXPECT_EQ(f.report["mover_collisions"]["contacts"].size(), 0u) << planner;
    double crossed = -1.0;
    for (const auto& row : f.rows)
      if (crossed < 0 && row[1] >= 10.0) crossed = row[0];
    EXPECT_GT(crossed, 5.0) << planner << ": through the doorway only after the walker left it";
    // The first plan that found the way, within a second of the walker leaving.
    double first_ok = -1.0;
    for (const auto& p : f.report["plans"])
      if (first_ok < 0 && p["ok"].get<bool>()) first_ok = p["t_s"].get<double>();
    EXPECT_GT(first_ok, 5.0) << planner;
    EXPECT_LT(first_ok, 6.5) << planner;
  }
}

// A box slides into the corridor 2 m ahead of the UAV flying at 2 m/s: it
// brakes from the first setpoint after the scan that shows it (in process
// the mission's replan does, the reflex stands by: NodeLoop's test of it
// holds the planner), and keeps at least its radius between its body and
// the box until it turns, then flies round it at the clearance it plans with.
TEST(Fly, TheReflexStopsShortOfABoxThatAppearsTwoMetresAhead) {
  // The box arrives at t = 4.1625 s (6.5 m at 40 m/s from behind the wall);
  // its face toward the UAV is x = 11.7 m.
  const std::string world = R"({"size": [30, 10], "border": true, "walls": [[0, 8, 30, 8]], "start": [2, 4], "goal": [28, 4],
      "movers": [{"kind": "box", "shape": "box", "size": [0.6, 3], "speed": 40, "mode": "once",
                  "path": [[12, 11], [12, 4.5]], "start": 4.0}]})";
  constexpr double kArrives = 4.0 + 6.5 / 40.0, kFace = 11.7, kRadius = 0.4, kMargin = 0.15;  // fly's default --margin
  auto box_distance = [](double x, double y) {  // to the box's outline, x 11.7 to 12.3, y 3 to 6
    const double dx = std::max({11.7 - x, 0.0, x - 12.3}), dy = std::max({3.0 - y, 0.0, y - 6.0});
    return std::hypot(dx, dy);
  };
  const Flown f = fly("reflex", world, "--robot-radius 0.4 --reflex-gap -1");
  // Braking, it holds its line (y = 4) until the replan turns it round the box.
  double gap_at_arrival = 0.0, braking_gap = 1e9, closest = 1e9, slowing_from = -1.0, speed_at_arrival = 0.0;
  bool turned = false;
  for (const auto& [t, x, y, vx] : f.rows) {
    if (std::fabs(t - kArrives) < 0.011) {
      gap_at_arrival = kFace - x;
      speed_at_arrival = vx;
    }
    if (t <= kArrives) continue;
    turned = turned || std::fabs(y - 4.0) >= 0.05;
    if (!turned) braking_gap = std::min(braking_gap, kFace - x);
    closest = std::min(closest, box_distance(x, y));
    if (t > kArrives && slowing_from < 0 && vx < speed_at_arrival - 0.05) slowing_from = t;
  }
  EXPECT_NEAR(gap_at_arrival, 2.0, 0.2) << "the test's premise: the box appears 2 m ahead";
  EXPECT_NEAR(speed_at_arrival, 2.0, 0.1) << "the test's premise: at 2 m/s";
  EXPECT_EQ(f.exit_code, 0) << f.report["end_reason"];
  EXPECT_EQ(f.report["mover_collisions"]["contacts"].size(), 0u);
  EXPECT_GE(braking_gap, 2 * kRadius) << "braking, the UAV's body stays at least its radius short of the box";
  EXPECT_GE(closest, kRadius + kMargin) << "flying round, the UAV keeps the clearance it plans with";
  // The next scan (10 Hz) is at most 0.1 s after the box arrives, the next
  // setpoint 0.02 s after it; the vehicle then needs a few physics steps.
  EXPECT_GT(slowing_from, kArrives);
  EXPECT_LT(slowing_from, kArrives + 0.1 + 0.02 + 0.05);
}

}  // namespace dqp::sim
