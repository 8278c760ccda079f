// Map fidelity: passages as wide as the world says they are. Worlds built
// here (0.2 m walls on a 0.1 m truth raster, placed off the planning grid's
// lines); every path is judged by dqp-sim against the truth raster, whose
// min_clearance_m is reported and must be at least the robot radius (0.4 m).
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support.hpp"

namespace dqp::sim {

using test::run;

namespace {

const std::string kSim = DQP_SIM_BINARY;
const std::vector<std::string> kCompletePlanners = {"astar", "rrt", "dynamic-q", "fixed-q:500"};

// Two 10 x 10 m rooms; the wall between them (x = 10) has one opening of
// `opening` m whose lower edge is at y = `from` (multiples of 0.1: the raster
// then holds exactly that opening). The only way from start to goal is through it.
std::string door_world(const std::filesystem::path& dir, double opening, double from) {
  char text[512];
  // A wall's ends are rounded by half its thickness: the centre lines stop 0.1 m short of the opening.
  std::snprintf(text, sizeof text,
                R"({"name": "door", "size": [20, 10], "wall_thickness": 0.2, "border": true,
                    "walls": [[10, 0, 10, %.2f], [10, %.2f, 10, 10]], "start": [5, 8], "goal": [15, 8]})",
                from - 0.1, from + opening + 0.1);
  char name[64];
  std::snprintf(name, sizeof name, "door-%.2f-at-%.2f.json", opening, from);
  const auto path = dir / name;
  test::write_file(path, text);
  return path.string();
}

struct Outcome {
  int exit_code;
  std::string err;
  nlohmann::json report;
};

Outcome plan_or_fly(const std::string& command, const std::string& world, double resolution, const std::string& planner,
                    const std::filesystem::path& dir) {
  const auto report = dir / "report.json";
  std::filesystem::remove(report);
  const auto r = run(kSim + " " + command + (command == "fly" ? " --quiet" : "") + " --world " + world +
                     " --resolution " + std::to_string(resolution) + " --planner " + planner + " --report " +
                     report.string());
  Outcome o{r.exit_code, r.err, nlohmann::json()};
  if (std::filesystem::exists(report)) o.report = nlohmann::json::parse(test::read_file(report));
  return o;
}

}  // namespace

// 1.4 m doors (0.3 m to spare each side of the 0.8 m robot) at 0.5 and 0.25 m,
// 1.2 m doors (0.2 m each side) at 0.25 m: every complete planner passes
// them, planning on the known map and flying with the LIDAR, at two
// placements against the grid.
TEST(Doorways, DoorsTheRobotFitsAreOpenForEveryCompletePlannerInPlanAndFly) {
  const auto dir = test::temp_dir("doorways");
  struct Case {
    double opening;
    double resolution;
  };
  for (const Case c : {Case{1.4, 0.5}, Case{1.4, 0.25}, Case{1.2, 0.25}})
    for (const double from : {4.3, 4.6}) {
      const std::string world = door_world(dir, c.opening, from);
      for (const std::string& planner : kCompletePlanners) {
        const std::string what = planner + " door " + std::to_string(c.opening) + " at " + std::to_string(from) +
                                 " res " + std::to_string(c.resolution);
        const Outcome p = plan_or_fly("plan", world, c.resolution, planner, dir);
        ASSERT_EQ(p.exit_code, 0) << what << ": " << p.err;
        EXPECT_GE(p.report["min_clearance_m"].get<double>(), 0.4) << what;
        if (c.opening < 1.4) continue;  // the 1.2 m door is a known-map case (flight keeps a margin: docs/maps.md)
        const Outcome f = plan_or_fly("fly", world, c.resolution, planner, dir);
        ASSERT_EQ(f.exit_code, 0) << what << " (fly): " << f.err;
        EXPECT_TRUE(f.report["reached_goal"].get<bool>()) << what;
        EXPECT_EQ(f.report["collisions"].get<int>(), 0) << what;
        EXPECT_GE(f.report["min_clearance_m"].get<double>(), 0.4) << what;
      }
    }
}

// A 0.7 m gap is narrower than the robot: no planner finds a way through.
TEST(Doorways, AGapNarrowerThanTheRobotIsClosed) {
  const auto dir = test::temp_dir("gap-closed");
  const std::string world = door_world(dir, 0.7, 4.3);
  for (const std::string& planner : kCompletePlanners) {
    const Outcome p = plan_or_fly("plan", world, 0.25, planner, dir);
    EXPECT_EQ(p.exit_code, 1) << planner;
    EXPECT_NE(p.err.find("no path"), std::string::npos) << planner << ": " << p.err;
  }
}

// A 0.9 m gap leaves 5 cm each side: RRT, which is not tied to cell centres,
// passes it with the clearance true to the walls. A grid planner needs a cell
// centre in the 0.1 m band between y = from + 0.4 and from + 0.5: at 0.5 m
// there is one for the gap at 4.3 (4.75) and none for the gap at 4.0, where
// A* finds no path rather than one that touches.
TEST(Doorways, ANinetyCentimetreGapIsPassedOnlyAtItsTrueClearance) {
  const auto dir = test::temp_dir("gap-0.9");
  const std::string world = door_world(dir, 0.9, 4.3);
  for (const char* planner : {"rrt", "astar"}) {
    const Outcome p = plan_or_fly("plan", world, 0.5, planner, dir);
    ASSERT_EQ(p.exit_code, 0) << planner << ": " << p.err;
    EXPECT_GE(p.report["min_clearance_m"].get<double>(), 0.4) << planner;
    EXPECT_LE(p.report["min_clearance_m"].get<double>(), 0.45 + 1e-9) << planner;  // the gap is the only way
  }
  const Outcome astar = plan_or_fly("plan", door_world(dir, 0.9, 4.0), 0.5, "astar", dir);
  EXPECT_EQ(astar.exit_code, 1) << astar.err;
  EXPECT_NE(astar.err.find("no path"), std::string::npos) << astar.err;
}

// A 1.0 m corridor (0.1 m to spare each side) between rooms, and trees off
// the grid's lines: planned through at 0.25 m by every complete planner.
TEST(Corridors, ACorridorALittleWiderThanTheRobotIsPlannedThrough) {
  const auto dir = test::temp_dir("corridor");
  const auto world = dir / "corridor.json";
  test::write_file(world, R"({"name": "corridor", "size": [14, 8], "wall_thickness": 0.2, "border": true,
    "walls": [[3, 3.5, 11, 3.5], [3, 4.7, 11, 4.7], [3, 0, 3, 3.5], [3, 4.7, 3, 8], [11, 0, 11, 3.5], [11, 4.7, 11, 8]],
    "trees": [[2.13, 2.37, 0.3], [12.21, 5.63, 0.3], [1.37, 4.61, 0.25]], "start": [1.5, 6.5], "goal": [12.5, 1.5]})");
  for (const std::string& planner : kCompletePlanners) {
    const Outcome p = plan_or_fly("plan", world.string(), 0.25, planner, dir);
    ASSERT_EQ(p.exit_code, 0) << planner << ": " << p.err;
    const double clearance = p.report["min_clearance_m"].get<double>();
    EXPECT_GE(clearance, 0.4) << planner;
    EXPECT_LE(clearance, 0.5 + 1e-9) << planner;  // the corridor's walls are 0.5 m from its centre line
    EXPECT_LE(p.report["path_length_m"].get<double>(), 15.0) << planner;
  }
}

// The 100 x 100 m forest of the budget tests (444 trees, the paper's outdoor
// density): dynamic Q-planning ends by convergence, not at its episode cap,
// at 0.5 m and 0.25 m, within 5 % of A*'s length on the same grid.
TEST(Convergence, DynamicQSettlesOnTheHundredMetreForest) {
  const auto dir = test::temp_dir("forest-convergence");
  const std::string forest = DQP_SOURCE_DIR "/tests/budget/worlds/forest-100x100.json";
  for (const double resolution : {0.5, 0.25}) {
    const Outcome astar = plan_or_fly("plan", forest, resolution, "astar", dir);
    ASSERT_EQ(astar.exit_code, 0) << astar.err;
    const Outcome q = plan_or_fly("plan", forest, resolution, "dynamic-q", dir);
    ASSERT_EQ(q.exit_code, 0) << q.err;
    EXPECT_TRUE(q.report["converged"].get<bool>()) << resolution;
    EXPECT_LT(q.report["episodes"].get<int>(), 3000) << resolution;
    EXPECT_LE(q.report["path_length_m"].get<double>(), 1.05 * astar.report["path_length_m"].get<double>()) << resolution;
    EXPECT_GE(q.report["min_clearance_m"].get<double>(), 0.4) << resolution;
  }
}

// Before the greedy walk the agent passes on every value still queued by its
// sweeps; a stale value can hold the walk on a route that is no longer the
// quickest (with a settle capped at one backup per move of the map, about one
// outdoor plan in four at 0.5 m took a route 2 % longer than A*'s: 10 of the
// 30 seeds here).
TEST(Convergence, DynamicQPlansOutdoorsAtHalfAMetreAreWithinOnePercentOfAStarForEverySeed) {
  const auto dir = test::temp_dir("outdoor-convergence");
  const Outcome astar = plan_or_fly("plan", "outdoor", 0.5, "astar", dir);
  ASSERT_EQ(astar.exit_code, 0) << astar.err;
  const double shortest = astar.report["path_length_m"].get<double>();
  const auto json = dir / "runs.json";
  const auto r = run(kSim + " bench --mode plan --world outdoor --resolution 0.5 --planner dynamic-q --seeds 30 --quiet --json " +
                     json.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto runs = nlohmann::json::parse(test::read_file(json))["planners"][0]["runs"];
  ASSERT_EQ(runs.size(), 30u);
  for (const auto& one : runs) {
    EXPECT_TRUE(one["converged"].get<bool>()) << "seed " << one["seed"];
    EXPECT_LE(one["path_length_m"].get<double>(), 1.01 * shortest) << "seed " << one["seed"];
  }
}

}  // namespace dqp::sim
