#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <queue>
#include <vector>

#include <dqp/planners/planning.hpp>
#include "test_helpers.hpp"

namespace dqp {

using test::make_map;
using test::occupy;

namespace {

// Reference: plain Dijkstra with A*'s move and cost rules, written
// independently (std containers, no heuristic).
double dijkstra_cost(const GridMap& map, CellCoord s, CellCoord g, bool eight) {
  const int moves[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
  std::vector<double> dist(static_cast<std::size_t>(map.cell_count()), INFINITY);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  dist[map.index(s)] = 0;
  open.push({0, map.index(s)});
  while (!open.empty()) {
    auto [d, cell] = open.top();
    open.pop();
    if (d > dist[cell]) continue;
    const CellCoord c = map.coord(cell);
    for (int m = 0; m < (eight ? 8 : 4); ++m) {
      const CellCoord n{c.x + moves[m][0], c.y + moves[m][1], 0};
      if (!map.traversable(n)) continue;
      const bool diag = moves[m][0] != 0 && moves[m][1] != 0;
      if (diag && (!map.traversable({c.x + moves[m][0], c.y, 0}) || !map.traversable({c.x, c.y + moves[m][1], 0})))
        continue;
      const double len = (diag ? std::sqrt(2.0) : 1.0) * map.resolution();
      const double nd = d + len * (map.risky(map.index(n)) ? 1.0 + map.safety().risk_weight : 1.0);
      if (nd < dist[map.index(n)]) {
        dist[map.index(n)] = nd;
        open.push({nd, map.index(n)});
      }
    }
  }
  return dist[map.index(g)];
}

struct Fixture {
  std::unique_ptr<PlannerSet> set = std::make_unique<PlannerSet>();
  std::unique_ptr<PlanOutput> out = std::make_unique<PlanOutput>();
  Status plan(const char* name, const GridMap& map, const Vec3& s, const Vec3& g, std::uint64_t seed) {
    PlannerSpec spec;
    EXPECT_TRUE(parse_planner(name, spec)) << name;
    return plan_path(set->select(spec), set->refiner, map, s, g, seed, RefineParams{}, *out);
  }
  void expect_collision_free(const GridMap& map) const {
    for (std::size_t k = 1; k < out->trajectory.size(); ++k)
      ASSERT_TRUE(map.segment_clear(out->trajectory[k - 1].position, out->trajectory[k].position, map.safety().robot_radius));
  }
};

}  // namespace

TEST(AStar, CostEqualsBruteForceDijkstraOnRandomGrids) {
  Fixture f;
  int compared = 0;
  for (bool eight : {true, false}) {
    for (std::uint64_t seed = 1; seed <= 30; ++seed) {
      auto map = make_map(18, 14, 1, 1.0, 0.4, 1.0);
      map->set_risk_weight(seed % 3 == 0 ? 0.0 : 0.7);
      Rng rng(seed);
      test::scatter_boxes(*map, rng, 8, {1, 1, 0}, {16, 12, 0});
      const double reference = dijkstra_cost(*map, {1, 1, 0}, {16, 12, 0}, eight);
      const Status st = f.plan(eight ? "astar" : "astar4", *map, map->cell_center({1, 1, 0}), map->cell_center({16, 12, 0}), seed);
      if (std::isinf(reference)) {
        EXPECT_EQ(st, Status::kNoPath) << seed;
        continue;
      }
      ASSERT_EQ(st, Status::kOk) << seed;
      EXPECT_NEAR(f.out->report.best_cost, reference, 1e-9) << "seed " << seed << (eight ? " 8-conn" : " 4-conn");
      ++compared;
    }
  }
  EXPECT_GT(compared, 40);
}

// A point robot (radius 0) still may not enter an obstacle's cell, cross a
// wall or cut an obstacle's corner on either side of a diagonal.
TEST(AStar, APointRobotNeitherCrossesAWallNorCutsACorner) {
  auto walled = make_map(12, 12, 1, 1.0, 0.0, 0.0);
  for (int y = 0; y < 12; ++y) occupy(*walled, 6, y);
  walled->update_layers();
  EXPECT_FALSE(walled->traversable({6, 5, 0}));
  Fixture wall;
  EXPECT_EQ(wall.plan("astar", *walled, walled->cell_center({5, 5, 0}), walled->cell_center({7, 5, 0}), 1), Status::kNoPath);
  for (const CellCoord blocked : {CellCoord{6, 5, 0}, CellCoord{5, 6, 0}}) {
    auto map = make_map(12, 12, 1, 1.0, 0.0, 0.0);
    occupy(*map, blocked.x, blocked.y);
    map->update_layers();
    Fixture f;
    ASSERT_EQ(f.plan("astar", *map, map->cell_center({5, 5, 0}), map->cell_center({6, 6, 0}), 1), Status::kOk);
    EXPECT_NEAR(f.out->report.best_cost, 2.0, 1e-9) << "obstacle at " << blocked.x << "," << blocked.y;
  }
}

TEST(AStar, EightConnectedCostIsTheOctileDistanceInFreeSpace) {
  auto map = make_map(20, 20);
  map->update_layers();
  Fixture f;
  ASSERT_EQ(f.plan("astar", *map, map->cell_center({2, 3, 0}), map->cell_center({17, 9, 0}), 1), Status::kOk);
  EXPECT_NEAR(f.out->report.best_cost, 9.0 + 6.0 * (std::sqrt(2.0) - 1.0) + 6.0, 1e-9);  // max + (sqrt2-1) min
}

TEST(AStar, RiskZoneChangesThePathWhenACheaperDetourExists) {
  // A post beside the straight line in an open room: at weight 0 A* brushes
  // past it, at a high weight it swings wide to stay out of the risk zone.
  auto map = make_map(40, 24, 1, 0.5, 0.4, 1.0);
  occupy(*map, 20, 13);
  map->update_layers();
  Fixture f;
  auto risk_of_raw = [&]() {
    double risk = 0;
    for (std::size_t i = 1; i < f.out->raw.size(); ++i) risk += map->segment_risk_length(f.out->raw[i - 1], f.out->raw[i]);
    return risk;
  };
  map->set_risk_weight(0.0);
  ASSERT_EQ(f.plan("astar", *map, {1.25, 6.25, 0}, {18.75, 6.25, 0}, 1), Status::kOk);
  const double risk_cheap = risk_of_raw();
  map->set_risk_weight(4.0);
  ASSERT_EQ(f.plan("astar", *map, {1.25, 6.25, 0}, {18.75, 6.25, 0}, 1), Status::kOk);
  EXPECT_GT(risk_cheap, 0.5);
  EXPECT_LT(risk_of_raw(), 0.05);
}

TEST(Baselines, RrtAndPsoNeverReturnACollidingTrajectory) {
  Fixture f;
  int rrt_ok = 0, pso_ok = 0;
  for (std::uint64_t seed = 1; seed <= 25; ++seed) {
    auto map = make_map(40, 40, 1, 0.5);
    Rng rng(100 + seed);
    test::scatter_boxes(*map, rng, 30, {2, 2, 0}, {37, 37, 0});
    const Vec3 s = map->cell_center({2, 2, 0}), g = map->cell_center({37, 37, 0});
    for (const char* name : {"rrt", "pso"}) {
      const Status st = f.plan(name, *map, s, g, seed);
      if (st != Status::kOk) {
        EXPECT_EQ(st, Status::kNoPath) << name << " seed " << seed;
        continue;
      }
      f.expect_collision_free(*map);
      (std::string(name) == "rrt" ? rrt_ok : pso_ok) += 1;
    }
  }
  EXPECT_GT(rrt_ok, 15);
  EXPECT_GT(pso_ok, 2);
}

TEST(Baselines, EveryPlannerIsDeterministicForASeed) {
  auto map = make_map(30, 30, 1, 0.5);
  Rng rng(77);
  test::scatter_boxes(*map, rng, 12, {2, 2, 0}, {27, 27, 0});
  const Vec3 s = map->cell_center({2, 2, 0}), g = map->cell_center({27, 27, 0});
  for (const char* name : {"astar", "astar4", "rrt", "pso", "dynamic-q", "fixed-q:100"}) {
    Fixture a, b;
    const Status sa = a.plan(name, *map, s, g, 9);
    const Status sb = b.plan(name, *map, s, g, 9);
    ASSERT_EQ(sa, sb) << name;
    ASSERT_EQ(a.out->trajectory.size(), b.out->trajectory.size()) << name;
    for (std::size_t k = 0; k < a.out->trajectory.size(); ++k)
      ASSERT_EQ(a.out->trajectory[k].position, b.out->trajectory[k].position) << name;
  }
}

TEST(Baselines, RrtAndPsoReportFailureWhenTheGoalIsWalledOff) {
  auto map = make_map(24, 24, 1, 0.5);
  test::wall_box(*map, 14, 20);
  Fixture f;
  EXPECT_EQ(f.plan("rrt", *map, {1.25, 1.25, 0}, {8.75, 8.75, 0}, 1), Status::kNoPath);
  EXPECT_EQ(f.out->report.iterations, 5000);
  EXPECT_GT(f.out->report.tree_size, 100);
  EXPECT_EQ(f.plan("pso", *map, {1.25, 1.25, 0}, {8.75, 8.75, 0}, 1), Status::kNoPath);
  EXPECT_EQ(f.plan("astar", *map, {1.25, 1.25, 0}, {8.75, 8.75, 0}, 1), Status::kNoPath);
}

TEST(PlannerNames, EveryBaselineIsInTheTableAndTheList) {
  PlannerSpec s;
  for (const char* name : {"astar", "astar4", "rrt", "pso"}) {
    EXPECT_TRUE(parse_planner(name, s)) << name;
    EXPECT_NE(std::strstr(planner_names(), name), nullptr) << name;
  }
  EXPECT_EQ(std::string(planner_names()), "astar, astar4, rrt, pso, dynamic-q, fixed-q:N");
  for (const char* bad : {"astar8", "rrt*", "PSO", "a*"}) EXPECT_FALSE(parse_planner(bad, s)) << bad;
}

// The planners write into the caller's vector, whatever its capacity: a path
// longer than it holds is kCapacityExceeded, never a write past its end.
TEST(Baselines, APathLongerThanTheCallersVectorIsCapacityExceeded) {
  auto map = make_map(40, 3);
  map->update_layers();
  auto astar = std::make_unique<AStarPlanner>();
  const Vec3 s = map->cell_center({1, 1, 0}), g = map->cell_center({38, 1, 0});
  PlanInput in{*map, s, g, {1, 1, 0}, {38, 1, 0}};
  Rng rng(1);
  PlanReport report;
  StaticVector<Vec3, 8> short_path;
  EXPECT_EQ(astar->find_path(in, rng, short_path, report), Status::kCapacityExceeded);
  EXPECT_LE(short_path.size(), 8u);
  StaticVector<Vec3, 64> room;
  ASSERT_EQ(astar->find_path(in, rng, room, report), Status::kOk);
  EXPECT_GT(room.size(), 8u);
  EXPECT_EQ(room.front(), s);
  EXPECT_EQ(room.back(), g);
  auto refiner = std::make_unique<PathRefiner>();
  StaticVector<Vec3, 1> one;
  EXPECT_EQ(refiner->prune(*map, room, RefineParams{}, one), Status::kCapacityExceeded);
}

}  // namespace dqp
