#include <gtest/gtest.h>

#include <cmath>

#include "dqp/planners/complexity.hpp"
#include "test_helpers.hpp"

namespace dqp {

using test::make_map;
using test::occupy;

TEST(Complexity, EmptyMapHasNoComplexityAndTheSmallestWindow) {
  auto map = make_map(10, 10);
  map->update_layers();
  const ComplexityTerms t = compute_complexity(*map, {0.5, 0.5, 0}, {9.5, 9.5, 0});
  EXPECT_EQ(t.num_obstacles, 0);
  EXPECT_DOUBLE_EQ(t.complexity, 0.0);
  EXPECT_EQ(stability_window(t.complexity, 10, 500), 10);
}

TEST(Complexity, FourCornerObstaclesByHand) {
  auto map = make_map(10, 10);
  occupy(*map, 0, 0);
  occupy(*map, 9, 0);
  occupy(*map, 0, 9);
  occupy(*map, 9, 9);
  map->update_layers();
  const ComplexityTerms t = compute_complexity(*map, {1.0, 5.0, 0}, {9.0, 5.0, 0});
  EXPECT_EQ(t.num_obstacles, 4);
  EXPECT_DOUBLE_EQ(t.density, 0.04);
  EXPECT_DOUBLE_EQ(t.goal_distance, 8.0);
  EXPECT_DOUBLE_EQ(t.avg_distance_expected, 0.5 * std::sqrt(100.0 / 4));  // 2.5
  EXPECT_DOUBLE_EQ(t.avg_distance_current, 9.0);
  EXPECT_DOUBLE_EQ(t.sdf, 9.0 / 2.5);
  EXPECT_DOUBLE_EQ(t.max_sdf, 2.1491);
  EXPECT_NEAR(t.complexity, 0.04 * (64.0 / 2.5) * (3.6 / 2.1491), 1e-12);
}

TEST(Complexity, GrowsWithObstaclesAndGoalDistance) {
  auto map = make_map(30, 30);
  for (int x = 5; x < 25; x += 4) occupy(*map, x, 15);
  map->update_layers();
  const double few = compute_complexity(*map, {1, 1, 0}, {28, 28, 0}).complexity;
  const double nearer = compute_complexity(*map, {1, 1, 0}, {10, 10, 0}).complexity;
  for (int y = 5; y < 25; y += 4) occupy(*map, 15, y);
  map->update_layers();
  const double more = compute_complexity(*map, {1, 1, 0}, {28, 28, 0}).complexity;
  EXPECT_GT(few, nearer);
  EXPECT_GT(more, few);
}

TEST(Complexity, WindowIsRoundedAndClamped) {
  EXPECT_EQ(stability_window(123.4, 10, 500), 123);
  EXPECT_EQ(stability_window(3.0, 10, 500), 10);
  EXPECT_EQ(stability_window(1e12, 10, 500), 500);
  EXPECT_EQ(stability_window(std::nan(""), 10, 500), 10);
}

}  // namespace dqp
