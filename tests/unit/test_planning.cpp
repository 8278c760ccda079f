#include <gtest/gtest.h>

#include <cstring>

#include <dqp/planners/planning.hpp>
#include "test_helpers.hpp"

namespace dqp {

using test::make_map;
using test::occupy;

TEST(PlannerNames, ParsesTheTableAndRejectsTheRest) {
  PlannerSpec s;
  ASSERT_TRUE(parse_planner("dynamic-q", s));
  EXPECT_EQ(s.kind, PlannerKind::kDynamicQ);
  ASSERT_TRUE(parse_planner("fixed-q:300", s));
  EXPECT_EQ(s.kind, PlannerKind::kFixedQ);
  EXPECT_EQ(s.episodes, 300);
  for (const char* bad : {"", "fixed-q", "fixed-q:", "fixed-q:0", "fixed-q:-3", "fixed-q:12x", "dynamic-qq",
                          "Dynamic-Q", "foo"}) {
    EXPECT_FALSE(parse_planner(bad, s)) << bad;
  }
  EXPECT_FALSE(parse_planner(nullptr, s));
  EXPECT_NE(std::strstr(planner_names(), "dynamic-q"), nullptr);
}

TEST(PlanPath, RejectsBadEndpointsAndStaleMaps) {
  auto map = make_map(10, 10);
  occupy(*map, 5, 5);
  auto planners = std::make_unique<PlannerSet>();
  auto out = std::make_unique<PlanOutput>();
  auto plan = [&](const Vec3& s, const Vec3& g) {
    return plan_path(planners->q, planners->refiner, *map, s, g, 1, {}, *out);
  };
  EXPECT_EQ(plan({1.5, 1.5, 0}, {8.5, 8.5, 0}), Status::kInvalidArgument);  // layers not updated
  map->update_layers();
  EXPECT_EQ(plan({5.5, 5.5, 0}, {8.5, 8.5, 0}), Status::kStartInvalid);     // inside the obstacle
  EXPECT_EQ(plan({1.5, 1.5, 0}, {5.2, 4.8, 0}), Status::kGoalInvalid);      // 0.2 m from it
  EXPECT_EQ(plan({1.5, 1.5, 0}, {10.5, 8.5, 0}), Status::kGoalInvalid);     // outside the map
  EXPECT_EQ(plan({1.5, 1.5, 0}, {8.5, 8.5, 0}), Status::kOk);
  EXPECT_GT(out->report.static_bytes, sizeof(GridMap));
}

TEST(PlanPath, UnknownCellsArePlannedThroughAndMarked) {
  auto map = make_map(20, 5);
  for (int x = 8; x < 12; ++x)
    for (int y = 0; y < 5; ++y) map->set_state({x, y, 0}, CellState::kUnknown);
  map->update_layers();
  auto planners = std::make_unique<PlannerSet>();
  auto out = std::make_unique<PlanOutput>();
  ASSERT_EQ(plan_path(planners->q, planners->refiner, *map, {1.5, 2.5, 0}, {18.5, 2.5, 0}, 1, {}, *out), Status::kOk);
  EXPECT_NEAR(out->report.unknown_length_m, 4.0, 0.15);
  int unknown = 0;
  for (const TrajectorySample& s : out->trajectory) unknown += s.known ? 0 : 1;
  EXPECT_GT(unknown, 30);
}

}  // namespace dqp
