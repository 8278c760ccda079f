// The dynamic window W in missions and on known maps (docs/dynamic-iterations.md):
// every plan's W is the documented formula applied to the terms that plan
// reported, W moves in flight, and it follows the world.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "support.hpp"

namespace dqp {

using test::run;

namespace {

const std::string kSim = DQP_SIM_BINARY;
const std::string kSource = DQP_SOURCE_DIR;

// docs/dynamic-iterations.md, written out again from the reported terms alone.
double complexity_from_terms(const nlohmann::json& t) {
  const int n = t["obstacles"].get<int>();
  if (n < 2) return 0.0;
  const double size = t["environment_size"].get<double>();
  const double density = std::min(1.0, n * 2.0 * 2.0 / size);
  const double expected = 0.5 * std::sqrt(size / n);
  const double grid = t["max_sdf"].get<double>() / 2.1491;
  const double sdf = t["avg_distance_current_m"].get<double>() / expected * grid;
  const double spread = std::min(1.0, sdf / (2.1491 * grid));
  const double d = t["goal_distance_m"].get<double>();
  return density * (d * d / expected) * spread;
}

int window_from_terms(const nlohmann::json& t, double complexity) {
  const double w = std::round(t["window_scale"].get<double>() * complexity);
  return std::clamp(w > 0 ? static_cast<int>(w) : 0, t["window_min"].get<int>(), t["window_max"].get<int>());
}

struct MissionWindows {
  std::vector<int> windows;
  double mean() const {
    double s = 0;
    for (int w : windows) s += w;
    return windows.empty() ? 0.0 : s / static_cast<double>(windows.size());
  }
  std::size_t distinct() const { return std::set<int>(windows.begin(), windows.end()).size(); }
};

MissionWindows fly_and_check(const std::string& world, const std::string& options) {
  const auto dir = test::temp_dir("window-" + world);
  const auto report = dir / "r.json";
  const auto r = run(kSim + " fly --quiet --world " + world + " --seed 1 " + options + " --report " + report.string());
  EXPECT_EQ(r.exit_code, 0) << world << " " << options << ": " << r.err;
  const auto rep = nlohmann::json::parse(test::read_file(report));
  MissionWindows m;
  for (const auto& plan : rep["plans"]) {
    if (!plan.contains("complexity_terms")) continue;
    const auto& t = plan["complexity_terms"];
    const double complexity = complexity_from_terms(t);
    EXPECT_NEAR(complexity, t["complexity"].get<double>(), 1e-6 * std::max(1.0, complexity)) << world << " " << options;
    EXPECT_EQ(plan["window"].get<int>(), window_from_terms(t, complexity)) << world << " " << options;
    m.windows.push_back(plan["window"].get<int>());
  }
  EXPECT_GE(m.windows.size(), 2u) << world << " " << options;
  return m;
}

}  // namespace

// Both worlds, both sensors, both modes: W is recomputed from every plan's
// terms, takes several values in a mission, and is larger among the trees.
TEST(DynamicWindow, FollowsWhatEachMissionHasIdentified) {
  std::size_t distinct = 0, missions = 0;
  for (const char* mode : {"", "--paper --resolution 1"}) {  // paper mode on the paper's grid
    for (const char* sensor : {"paper", "lidar"}) {
      const std::string options = std::string("--sensor ") + sensor + " " + mode;
      const MissionWindows indoor = fly_and_check("indoor", options);
      const MissionWindows outdoor = fly_and_check("outdoor", options);
      EXPECT_GT(outdoor.mean(), indoor.mean()) << options;
      distinct += indoor.distinct() + outdoor.distinct();
      missions += 2;
    }
  }
  EXPECT_GE(static_cast<double>(distinct) / static_cast<double>(missions), 3.0);
}

// Known forests of 25 to 800 trees on the same 100 x 100 m (each holds the
// one before: make_forest.py draws the same sequence): W never falls.
TEST(DynamicWindow, NeverFallsAsAKnownForestGrowsDenser) {
  const auto dir = test::temp_dir("window-forests");
  int last = 0;
  for (const int trees : {25, 50, 100, 200, 444, 800}) {
    const auto world = dir / ("forest" + std::to_string(trees) + ".json");
    const auto report = dir / ("r" + std::to_string(trees) + ".json");
    ASSERT_EQ(run("python3 " + kSource + "/tests/budget/make_forest.py " + world.string() + " " + std::to_string(trees)).exit_code, 0);
    const auto r = run(kSim + " plan --world " + world.string() + " --resolution 1 --report " + report.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto rep = nlohmann::json::parse(test::read_file(report));
    const int w = rep["window"].get<int>();
    EXPECT_GE(w, last) << trees << " trees";
    last = w;
  }
  EXPECT_GT(last, 10);
}

// An office of 3 x 3 rooms joined by staggered doorways: many routes through
// the doors of about the same length. On the known map the learnt path is as
// short as A*'s (within 2 %) for every seed, at 1 and 0.5 m.
TEST(DynamicWindow, FindsTheShortestRouteThroughAnOffice) {
  const auto dir = test::temp_dir("window-office");
  for (const char* resolution : {"1", "0.5"}) {
    const auto report = dir / (std::string("r") + resolution + ".json");
    const auto r = run(kSim + " bench --mode plan --quiet --world " + kSource + "/tests/bench/worlds/office-3x3.json" +
                       " --resolution " + resolution + " --reps 20 --jobs 2 --planners astar,dynamic-q --json " +
                       report.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto rep = nlohmann::json::parse(test::read_file(report));
    std::map<int, double> astar, learnt;  // by seed
    for (const auto& planner : rep["planners"]) {
      auto& lengths = planner["planner"] == "astar" ? astar : learnt;
      for (const auto& one : planner["runs"]) {
        EXPECT_TRUE(one["ok"].get<bool>()) << planner["planner"] << " seed " << one["seed"];
        lengths[one["seed"].get<int>()] = one["path_length_m"].get<double>();
      }
    }
    ASSERT_EQ(astar.size(), 20u);
    ASSERT_EQ(learnt.size(), 20u);
    for (const auto& [seed, length] : learnt)
      EXPECT_LE(length, 1.02 * astar[seed]) << resolution << " m, seed " << seed;
  }
}

}  // namespace dqp
