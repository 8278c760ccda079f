// OMPL's planners as peers: the same map, clearance test and refinement as the
// dqp planners, in plan, fly and the campaign bench, and refused where they
// cannot run (on the bus: dqp-node has no OMPL).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support.hpp"

namespace dqp::sim {

namespace {
const std::string kSim = DQP_SIM_BINARY;
constexpr double kShortestIndoorM = 34.44;  // the paper's world, known map (docs/results.md)
constexpr double kRobotRadiusM = 0.4;
}  // namespace

TEST(OmplPeers, PlanTheIndoorWorldCollisionFreeThroughTheSharedRefinement) {
  const auto dir = test::temp_dir("ompl-plan");
  // The anytime planners with a time limit that finds a path in a sanitized build too.
  for (const char* planner : {"ompl-rrtstar:500", "ompl-rrtconnect", "ompl-informed-rrtstar:500", "ompl-bitstar:500"}) {
    const auto report_path = dir / (std::string(planner).substr(0, std::string(planner).find(':')) + ".json");
    const auto r = test::run(kSim + " plan --world indoor --planner " + planner + " --report " + report_path.string());
    ASSERT_EQ(r.exit_code, 0) << planner << ": " << r.err;
    const auto rep = nlohmann::json::parse(test::read_file(report_path));
    EXPECT_TRUE(rep["collision_free"].get<bool>()) << planner;
    EXPECT_GE(rep["min_clearance_m"].get<double>(), kRobotRadiusM) << planner;
    // The refinement ran on OMPL's path: pruning never lengthens it.
    EXPECT_LE(rep["pruned_length_m"].get<double>(), rep["raw_length_m"].get<double>() + 1e-9) << planner;
    EXPECT_LT(rep["path_length_m"].get<double>(), kShortestIndoorM * 1.10) << planner;
    EXPECT_GT(rep["tree_size"].get<int>(), 1) << planner;
  }
  // RRTConnect stops at its first solution and samples from the run's seed: the same path again.
  std::string paths[2];
  for (std::string& csv : paths) {
    ASSERT_EQ(test::run(kSim + " plan --world indoor --planner ompl-rrtconnect --seed 2 --path " + (dir / "p.csv").string()).exit_code, 0);
    csv = test::read_file(dir / "p.csv");
  }
  EXPECT_GT(test::count_lines(paths[0]), 10);
  EXPECT_EQ(paths[0], paths[1]);
  // An anytime planner keeps improving until its time limit: the plan takes at least that.
  // Whether it found a path in that time or not (a slow sanitized build), it used all of it.
  const auto limited = dir / "limited.json";
  const int code = test::run(kSim + " plan --world indoor --planner ompl-rrtstar:30 --report " + limited.string()).exit_code;
  ASSERT_TRUE(code == 0 || code == 1) << code;
  EXPECT_GE(nlohmann::json::parse(test::read_file(limited))["plan_ms"].get<double>(), 30.0);
}

TEST(OmplPeers, FlyMissionsInTheCampaignBesideTheDqpPlanners) {
  const auto dir = test::temp_dir("ompl-bench");
  const auto r = test::run(kSim + " bench --quiet --mode fly --world indoor --planners ompl-rrtconnect,astar --reps 1 --jobs 2 "
                                  "--json " + (dir / "b.json").string() + " --markdown " + (dir / "b.md").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto b = nlohmann::json::parse(test::read_file(dir / "b.json"));
  ASSERT_EQ(b["planners"].size(), 2u);
  for (const auto& p : b["planners"]) {
    EXPECT_EQ(p["successes"].get<int>(), 1) << p["planner"];
    EXPECT_EQ(p["collisions"].get<int>(), 0) << p["planner"];
    EXPECT_GE(p["min_clearance_m"].get<double>(), kRobotRadiusM) << p["planner"];
    EXPECT_GT(p["peak_rss_kb"].get<double>(), 1000.0) << p["planner"];  // each run's own process
    EXPECT_GT(p["plan_cpu_ms"]["mean"].get<double>(), 0.0) << p["planner"];  // the planner thread's CPU
  }
  const std::string md = test::read_file(dir / "b.md");
  EXPECT_NE(md.find("| ompl-rrtconnect |"), std::string::npos);
  EXPECT_NE(md.find("peak RSS MiB"), std::string::npos);
  EXPECT_NE(md.find("CPU ms per plan"), std::string::npos);
}

TEST(OmplPeers, AreRefusedWithAReasonWhereTheyCannotRun) {
  test::expect_one_line_refusal(kSim + " fly --world indoor --planner ompl-rrtstar --bus vcan0", "dqp-node is built without OMPL");
  test::expect_one_line_refusal(kSim + " fly --world indoor --planner ompl-bitstar --node-args", "dqp-node is built without OMPL");
  test::expect_one_line_refusal(kSim + " plan --world indoor --planner ompl-prm", "unknown OMPL planner");
  test::expect_one_line_refusal(kSim + " plan --world indoor --planner ompl-rrtstar:0", "[1, 60000]");
  test::expect_one_line_refusal(kSim + " plan --world indoor --planner ompl-rrtstar:nan", "[1, 60000]");
  test::expect_one_line_refusal(kSim + " bench --world indoor --planners astar,ompl-rrt --reps 1", "unknown OMPL planner");
}

}  // namespace dqp::sim
