#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include <dqp/sim/quadrotor.hpp>
#include "support.hpp"

namespace dqp::sim {

using test::run;

namespace {

const std::string kSim = DQP_SIM_BINARY;
constexpr double kDt = 1.0 / 400.0;

}  // namespace

// Stated errors: a 2 m step settles to within 5 cm in 4 s with less than 20 cm
// overshoot, holding height within 10 cm.
TEST(Controller, TracksAStep) {
  Quadrotor quad;
  quad.hover_at({0, 0, 3.2});
  Controller ctl;
  Setpoint sp;
  sp.position = Vec3(2.0, 0.0, 3.2);
  double overshoot = 0.0, height_error = 0.0;
  for (int i = 0; i < static_cast<int>(4.0 / kDt); ++i) {
    quad.step(kDt, ctl.command(quad.state(), quad.params(), sp), Eigen::Vector3d::Zero());
    overshoot = std::max(overshoot, quad.state().p.x() - 2.0);
    height_error = std::max(height_error, std::fabs(quad.state().p.z() - 3.2));
  }
  EXPECT_LT((quad.state().p - sp.position).norm(), 0.05);
  EXPECT_LT(overshoot, 0.2);
  EXPECT_LT(height_error, 0.1);
  EXPECT_LT(quad.state().v.norm(), 0.05);
}

// A replan that reverses direction also reverses the yaw setpoint: the vehicle
// must still brake and turn back (the SO(3) attitude error vanishes near 180
// degrees; the controller must not coast on).
TEST(Controller, BrakesAndTurnsBackWhenTheYawSetpointReverses) {
  Quadrotor quad;
  quad.hover_at({0, 0, 3.2});
  quad.state().v = Eigen::Vector3d(2.1, 0.0, 0.0);  // flying east
  Controller ctl;
  Setpoint sp;
  sp.position = Vec3(-0.5, 0.0, 3.2);  // go back there, facing west
  sp.yaw = M_PI;
  double furthest = 0.0;
  for (int i = 0; i < static_cast<int>(3.0 / kDt); ++i) {
    quad.step(kDt, ctl.command(quad.state(), quad.params(), sp), Eigen::Vector3d::Zero());
    furthest = std::max(furthest, quad.state().p.x());
  }
  EXPECT_LT(furthest, 0.8);                           // braked within 0.8 m
  EXPECT_NEAR(quad.state().p.x(), -0.5, 0.3);          // came back to the new start
  EXPECT_GT(std::fabs(quad.state().yaw()), 2.0);       // turning to face west (yaw torque is limited)
}

// A 3 m circle at 1.5 m/s with velocity feed-forward: after 3 s of settling,
// the position error stays below 25 cm; the yaw follows the tangent.
TEST(Controller, TracksACircle) {
  Quadrotor quad;
  quad.hover_at({3.0, 0.0, 3.2});
  Controller ctl;
  const double r = 3.0, v = 1.5, w = v / r;
  double worst = 0.0;
  for (int i = 0; i < static_cast<int>(15.0 / kDt); ++i) {
    const double t = i * kDt;
    Setpoint sp;
    sp.position = Vec3(r * std::cos(w * t), r * std::sin(w * t), 3.2);
    sp.velocity = Vec3(-v * std::sin(w * t), v * std::cos(w * t), 0.0);
    sp.yaw = w * t + M_PI / 2;
    quad.step(kDt, ctl.command(quad.state(), quad.params(), sp), Eigen::Vector3d::Zero());
    if (t > 3.0) worst = std::max(worst, (quad.state().p - sp.position).norm());
  }
  EXPECT_LT(worst, 0.25);
}

TEST(Controller, HoldsPositionInWind) {
  Quadrotor quad;
  quad.hover_at({0, 0, 3.2});
  Controller ctl;
  Wind wind(2.0, 5);
  Setpoint sp;
  sp.position = Vec3(0, 0, 3.2);
  double worst = 0.0;
  for (int i = 0; i < static_cast<int>(20.0 / kDt); ++i) {
    quad.step(kDt, ctl.command(quad.state(), quad.params(), sp), wind.force(i * kDt, kDt));
    if (i * kDt > 2.0) worst = std::max(worst, (quad.state().p - sp.position).norm());
  }
  EXPECT_GT(worst, 0.01);  // the gusts do push
  EXPECT_LT(worst, 0.5);
}

class WorldMission : public ::testing::TestWithParam<const char*> {};

TEST_P(WorldMission, ReachesTheGoalWithoutCollision) {
  const auto dir = test::temp_dir(std::string("fly-") + GetParam());
  const auto r = run(kSim + " fly --quiet --world " + GetParam() + " --seed 1 --report " + (dir / "r.json").string() +
                     " --trace " + (dir / "t.csv").string() + " --svg " + (dir / "f.svg").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rep = nlohmann::json::parse(test::read_file(dir / "r.json"));
  EXPECT_TRUE(rep["reached_goal"].get<bool>());
  EXPECT_EQ(rep["collisions"].get<int>(), 0);
  EXPECT_GE(rep["min_clearance_m"].get<double>(), 0.4);
  for (const char* key : {"flown_length_m", "mission_time_s", "replans", "plan_ms", "plans"})
    EXPECT_TRUE(rep.contains(key)) << key;
  for (const char* key : {"mean", "min", "max"}) EXPECT_TRUE(rep["plan_ms"].contains(key)) << key;
  ASSERT_GE(rep["plans"].size(), 2u);  // an unknown world means replans
  for (const char* key : {"t_s", "plan_ms", "episodes", "window", "ok"}) EXPECT_TRUE(rep["plans"][0].contains(key)) << key;
  const std::string trace = test::read_file(dir / "t.csv");
  EXPECT_EQ(trace.rfind("t,x,y,z,vx,vy,vz,yaw\n", 0), 0u);
  EXPECT_GE(test::count_lines(trace) - 1, static_cast<int>(20 * rep["mission_time_s"].get<double>()));
  const std::string svg = test::read_file(dir / "f.svg");
  EXPECT_NE(svg.find("episode reward"), std::string::npos);
  EXPECT_NE(svg.find("obstacles the LIDAR found"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Paper, WorldMission, ::testing::Values("indoor", "outdoor"));

// A LIDAR noisier than the default (sigma 0.05 m, 0.02 by default) scatters
// every wall's returns over sub-cells nearer and nearer the vehicle. The path
// check must treat that as noise: it once replanned at every return inside the
// planning radius (indoors 14,135 replans and no arrival in 300 s; seeds 3
// and 4 below never arrived). Plan time is charged, as on the vehicle.
TEST(Fly, ANoisyLidarNeitherStallsNorReplansAtEveryReturn) {
  const auto dir = test::temp_dir("fly-noisy");
  const auto r = run(kSim + " bench --mode fly --quiet --charge-plan-time --lidar-noise 0.05 --max-time 60 --world indoor" +
                     " --first-seed 3 --seeds 2 --jobs 2 --json " + (dir / "b.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto bench = nlohmann::json::parse(test::read_file(dir / "b.json"));
  ASSERT_EQ(bench["planners"][0]["runs"].size(), 2u);
  for (const auto& run : bench["planners"][0]["runs"]) {
    EXPECT_TRUE(run["success"].get<bool>()) << "seed " << run["seed"] << ": " << run["end_reason"];
    EXPECT_LT(run["replans"].get<int>(), 60) << "seed " << run["seed"];
  }
}

// The paper's unknown-world numbers come from a sensor that reveals every
// obstacle in line of sight: with it the indoor detour under the long wall
// (a dead end a 10 m LIDAR sees too late) is not flown.
TEST(Fly, ThePaperSensorFliesIndoorsWithinThreePercentOfTheShortest) {
  const auto dir = test::temp_dir("fly-paper-sensor");
  const auto r = run(kSim + " fly --quiet --world indoor --sensor paper --seed 2 --report " + (dir / "r.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rep = nlohmann::json::parse(test::read_file(dir / "r.json"));
  EXPECT_LE(rep["flown_length_m"].get<double>(), 34.44 * 1.03);
  EXPECT_EQ(rep["collisions"].get<int>(), 0);
  const auto lidar = run(kSim + " fly --quiet --world indoor --seed 2 --report " + (dir / "l.json").string());
  ASSERT_EQ(lidar.exit_code, 0) << lidar.err;
  const auto lrep = nlohmann::json::parse(test::read_file(dir / "l.json"));
  EXPECT_GT(lrep["flown_length_m"].get<double>(), rep["flown_length_m"].get<double>());
  const auto mixed = run(kSim + " fly --quiet --sensor paper --lidar-range 5");
  EXPECT_EQ(mixed.exit_code, 2);
  EXPECT_NE(mixed.err.find("--sensor paper"), std::string::npos) << mixed.err;
}

TEST(Fly, SameSeedSameFlight) {
  const auto dir = test::temp_dir("fly-seed");
  auto trace = [&](int seed, const std::string& file) {
    const auto r = run(kSim + " fly --quiet --world outdoor --max-time 5 --seed " + std::to_string(seed) + " --trace " +
                       (dir / file).string());
    EXPECT_NE(r.exit_code, 2) << r.err;  // 5 s is too short to arrive: exit 1 (timeout) is expected
    return test::read_file(dir / file);
  };
  const std::string a = trace(3, "a.csv"), b = trace(3, "b.csv"), c = trace(4, "c.csv");
  EXPECT_GT(test::count_lines(a), 200);
  EXPECT_EQ(a, b);  // simulated time, seeded LIDAR noise and planner: bit for bit
  EXPECT_NE(a, c);  // another seed (planner and LIDAR noise), another flight
}

TEST(Fly, WalledOffGoalEndsWithExitOneAndAReason) {
  const auto dir = test::temp_dir("fly-walled");
  // 20 x 12 m, the goal inside a closed box on the right.
  std::string map = "type octile\nheight 12\nwidth 20\nmap\n";
  for (int row = 0; row < 12; ++row) {
    std::string line(20, '.');
    if (row >= 3 && row <= 8) {
      line[12] = line[18] = '@';
      if (row == 3 || row == 8)
        for (int c = 12; c <= 18; ++c) line[c] = '@';
    }
    map += line + "\n";
  }
  test::write_file(dir / "walled.map", map);
  const auto r = run(kSim + " fly --quiet --world " + (dir / "walled.map").string() +
                     " --start 2,6 --goal 15.5,6 --max-time 120 --report " + (dir / "r.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no path"), std::string::npos) << r.err;
  const auto rep = nlohmann::json::parse(test::read_file(dir / "r.json"));
  EXPECT_FALSE(rep["reached_goal"].get<bool>());
  EXPECT_LT(rep["mission_time_s"].get<double>(), 60.0);  // gave up when it saw the box, not at the timeout
}

TEST(Fly, ACollisionEndsTheMissionWithExitOneAndWhereItHappened) {
  const auto dir = test::temp_dir("fly-crash");
  // 30 N gusts on a 1.5 kg vehicle are beyond what its controller can hold.
  const auto r = run(kSim + " fly --quiet --wind 30 --report " + (dir / "r.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("collision at t = "), std::string::npos) << r.err;
  const auto rep = nlohmann::json::parse(test::read_file(dir / "r.json"));
  EXPECT_FALSE(rep["reached_goal"].get<bool>());
  EXPECT_FALSE(rep["success"].get<bool>());
  EXPECT_EQ(rep["collisions"].get<int>(), 1);
  EXPECT_LT(rep["min_clearance_m"].get<double>(), 0.4);
  const std::string reason = rep["end_reason"].get<std::string>();
  EXPECT_NE(reason.find("robot radius"), std::string::npos);
  // It ended there: the mission time is the moment of the collision.
  const double t_hit = std::stod(reason.substr(reason.find("t = ") + 4));
  EXPECT_NEAR(rep["mission_time_s"].get<double>(), t_hit, 0.01);
}

TEST(Fly, BadInputIsOneLineAndExitTwo) {
  for (const char* args : {"fly --speed 0", "fly --planner nope", "fly --start 1,1,1,1", "fly --world nowhere.map",
                           "fly --beams 0", "fly --goal 15.0,5.0", "fly --lidar-range 0.5",
                           "fly --height nan", "fly --wind -3", "fly --max-time inf", "fly --lidar-dropout 1",
                           "fly --lidar-noise -1", "fly --lidar-rate 1000", "fly --report /nonexistent-dir/r.json"}) {
    const auto r = run(kSim + " " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << args << "\n" << r.err;
  }
}

}  // namespace dqp::sim
