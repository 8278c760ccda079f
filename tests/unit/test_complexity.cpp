#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <dqp/planners/complexity.hpp>
#include "test_helpers.hpp"

namespace dqp {

using test::make_map;
using test::occupy;

namespace {

// compute_complexity with its scratch on the heap (the planner lends its own).
struct Meter {
  std::unique_ptr<ObstacleObjects> objects = std::make_unique<ObstacleObjects>();
  ComplexityTerms operator()(const GridMap& map, const Vec3& start, const Vec3& goal) {
    std::vector<std::uint8_t> mark(static_cast<std::size_t>(map.cell_count()));
    std::vector<std::int32_t> queue(mark.size());
    return compute_complexity(map, start, goal, *objects, mark, queue);
  }
};

// Brute-force mean nearest-neighbour distance of points.
double brute_mean_nearest(const std::vector<Vec3>& points) {
  double sum = 0.0;
  for (std::size_t a = 0; a < points.size(); ++a) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t b = 0; b < points.size(); ++b) {
      if (a != b) best = std::min(best, (points[a] - points[b]).norm());
    }
    sum += best;
  }
  return sum / static_cast<double>(points.size());
}

}  // namespace

TEST(Complexity, EmptyMapHasNoComplexityAndTheSmallestWindow) {
  auto map = make_map(10, 10);
  map->update_layers();
  const ComplexityTerms t = Meter{}(*map, {0.5, 0.5, 0}, {9.5, 9.5, 0});
  EXPECT_EQ(t.num_obstacles, 0);
  EXPECT_DOUBLE_EQ(t.complexity, 0.0);
  EXPECT_EQ(stability_window(t.complexity, 1.0, 10, 500), 10);
}

TEST(Complexity, FourSpreadObstaclesByHand) {
  // Four one-cell obstacles two cells apart on a known 400 m^2: 4 obstacles
  // of one 2 m tile each (density 16 / 400), each 2 m from its nearest
  // neighbour, against 0.5 * sqrt(400 / 4) = 5 m for a random spread.
  auto map = make_map(20, 20);
  occupy(*map, 5, 5);
  occupy(*map, 7, 5);
  occupy(*map, 5, 7);
  occupy(*map, 7, 7);
  map->update_layers();
  const ComplexityTerms t = Meter{}(*map, {1.0, 10.0, 0}, {19.0, 10.0, 0});
  EXPECT_EQ(t.num_obstacles, 4);
  EXPECT_EQ(t.occupied_cells, 4);
  EXPECT_DOUBLE_EQ(t.environment_size, 400.0);
  EXPECT_DOUBLE_EQ(t.density, 0.04);
  EXPECT_DOUBLE_EQ(t.goal_distance, 18.0);
  EXPECT_DOUBLE_EQ(t.avg_distance_expected, 5.0);
  EXPECT_TRUE(t.spacing_measured);
  EXPECT_NEAR(t.avg_distance_current, 2.0, 1e-6);
  EXPECT_NEAR(t.sdf, 0.4, 1e-6);
  EXPECT_DOUBLE_EQ(t.max_sdf, 2.1491);
  EXPECT_NEAR(t.complexity, 0.04 * (324.0 / 5.0) * (0.4 / 2.1491), 1e-6);
}

TEST(Complexity, ASpreadBeyondRegularPackingCountsAsRegular) {
  // Four corner cells of a 10 x 10 map are 9 m apart, 3.6 times the 2.5 m of
  // a random spread: more than any packing of the area, so the factor is 1.
  auto map = make_map(10, 10);
  occupy(*map, 0, 0);
  occupy(*map, 9, 0);
  occupy(*map, 0, 9);
  occupy(*map, 9, 9);
  map->update_layers();
  const ComplexityTerms t = Meter{}(*map, {1.0, 5.0, 0}, {9.0, 5.0, 0});
  EXPECT_NEAR(t.avg_distance_current, 9.0, 1e-5);
  EXPECT_NEAR(t.sdf, 3.6, 1e-5);
  EXPECT_NEAR(t.complexity, 0.16 * (64.0 / 2.5), 1e-9);
}

TEST(Complexity, AnObstacleIsAConnectedGroupOfAtMostTwoMetres) {
  auto map = make_map(30, 30);
  occupy(*map, 20, 20);  // two cells touching at a corner, 2 m across: one obstacle
  occupy(*map, 21, 21);
  occupy(*map, 2, 24);   // a lone cell: one obstacle
  for (int x = 3; x < 9; ++x) occupy(*map, x, 10);  // a 6 m wall: one obstacle per 2 m tile it crosses
  map->update_layers();
  Meter meter;
  const ComplexityTerms t = meter(*map, {1, 1, 0}, {28, 28, 0});
  // The wall's cells 3 | 4 5 | 6 7 | 8 fall in the tiles 2-3, 4-5, 6-7, 8-9.
  EXPECT_EQ(t.num_obstacles, 6);
  EXPECT_EQ(t.occupied_cells, 9);
  // Centroids (21, 21), (2.5, 24.5), wall pieces (3.5, 10.5), (5, 10.5),
  // (7, 10.5), (8.5, 10.5): nearest distances below, by hand.
  const double pair = std::hypot(12.5, 10.5);     // pair -> last piece
  const double lone = std::hypot(1.0, 14.0);      // lone cell -> first piece
  const double pieces = 1.5 + 1.5 + 1.5 + 1.5;  // each piece to its neighbour
  EXPECT_NEAR(t.avg_distance_current, (pair + lone + pieces) / 6, 1e-5);
}

TEST(Complexity, TheEnvironmentIsWhatTheMapKnows) {
  // A map built in flight: only what the scans crossed is known. The density
  // and the expected spacing are those of the known part.
  auto map = make_map(40, 40);
  map->fill(CellState::kUnknown);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) map->set_state({x, y, 0}, CellState::kFree);
  occupy(*map, 5, 5);
  occupy(*map, 15, 5);
  map->update_layers();
  const ComplexityTerms t = Meter{}(*map, {1, 1, 0}, {39, 39, 0});
  EXPECT_DOUBLE_EQ(t.environment_size, 200.0);
  EXPECT_DOUBLE_EQ(t.density, 2 * 4.0 / 200.0);
  EXPECT_DOUBLE_EQ(t.avg_distance_expected, 0.5 * std::sqrt(100.0));
}

TEST(Complexity, TouchingAcrossLayersJoinsObstaclesIn3d) {
  auto map = make_map(10, 10, 4);
  occupy(*map, 2, 2, 0);
  occupy(*map, 3, 3, 1);  // touches (2, 2, 0) at a corner: the same obstacle
  occupy(*map, 7, 7, 3);
  map->update_layers();
  const ComplexityTerms t = Meter{}(*map, {0.5, 0.5, 0.5}, {9.5, 9.5, 3.5});
  EXPECT_EQ(t.num_obstacles, 2);
  EXPECT_NEAR(t.avg_distance_current, std::sqrt(4.5 * 4.5 * 2 + 2.5 * 2.5), 1e-5);
  EXPECT_DOUBLE_EQ(t.max_sdf, 2.0262);
}

TEST(Complexity, TheSameWorldGivesTheSameTermsAtEveryResolution) {
  // Thin walls and small posts, as boxes in metres: the cell size changes how
  // many cells they touch, not how many obstacles there are.
  std::vector<double> complexities;
  for (const double res : {1.0, 0.5, 0.25}) {
    const int n = static_cast<int>(std::lround(40.0 / res));
    auto map = make_map(n, n, 1, res);
    map->add_obstacle_box(5.1, 10.1, 30.1, 10.3);   // a 20 cm wall across the 2 m tiles 2..15
    map->add_obstacle_box(12.1, 20.1, 12.3, 35.1);  // another across the tiles 10..17
    for (int i = 0; i < 6; ++i) {                   // 30 cm posts
      const double x = 20.1 + 3.0 * i;
      map->add_obstacle_box(x, 25.1, x + 0.3, 25.4);
    }
    map->update_layers();
    const ComplexityTerms t = Meter{}(*map, {2, 2, 0}, {38, 38, 0});
    EXPECT_EQ(t.num_obstacles, 14 + 8 + 6) << res;
    EXPECT_DOUBLE_EQ(t.density, 28 * 4.0 / 1600.0) << res;
    complexities.push_back(t.complexity);
  }
  const auto [lo, hi] = std::minmax_element(complexities.begin(), complexities.end());
  EXPECT_LT(*hi / *lo, 1.1);
}

TEST(Complexity, BucketedNearestNeighboursAgreeWithBruteForce) {
  // One-cell obstacles two cells apart or more (never touching), spread
  // evenly, clustered in a corner with a few far away, and in one row.
  Rng rng(7);
  for (int layout = 0; layout < 3; ++layout) {
    for (int trial = 0; trial < 10; ++trial) {
      const int nx = 60 + static_cast<int>(rng.below(80));
      const int ny = 20 + static_cast<int>(rng.below(100));
      auto map = make_map(nx, ny);
      std::vector<Vec3> centres;
      const int wanted = 2 + static_cast<int>(rng.below(300));
      for (int k = 0; k < wanted * 4 && static_cast<int>(centres.size()) < wanted; ++k) {
        int x, y;
        if (layout == 0) {
          x = static_cast<int>(rng.below(static_cast<std::uint32_t>(nx)));
          y = static_cast<int>(rng.below(static_cast<std::uint32_t>(ny)));
        } else if (layout == 1) {
          const bool far = rng.below(20) == 0;
          x = far ? nx - 1 - static_cast<int>(rng.below(3)) : static_cast<int>(rng.below(12));
          y = far ? ny - 1 - static_cast<int>(rng.below(3)) : static_cast<int>(rng.below(12));
        } else {
          x = static_cast<int>(rng.below(static_cast<std::uint32_t>(nx)));
          y = ny / 2;
        }
        bool touches = false;
        for (const Vec3& c : centres) {
          touches = touches || (std::abs(c.x() - (x + 0.5)) < 1.9 && std::abs(c.y() - (y + 0.5)) < 1.9);
        }
        if (touches) continue;
        occupy(*map, x, y);
        centres.emplace_back(x + 0.5, y + 0.5, 0.0);
      }
      map->update_layers();
      if (centres.size() < 2) continue;
      const ComplexityTerms t = Meter{}(*map, {0.5, 0.5, 0}, {nx - 0.5, ny - 0.5, 0});
      ASSERT_EQ(t.num_obstacles, static_cast<int>(centres.size()));
      EXPECT_NEAR(t.avg_distance_current, brute_mean_nearest(centres), 1e-4)
          << "layout " << layout << " trial " << trial << " " << nx << " x " << ny;
    }
  }
}

TEST(Complexity, MoreObstaclesThanTheBoardKeepsAreCountedAndTheirSpacingIsNotGuessed) {
  // A checkerboard of isolated cells, two apart: more objects than kMaxObstacles.
  const int side = 2 * static_cast<int>(std::ceil(std::sqrt(static_cast<double>(kMaxObstacles) + 1.0)));
  ASSERT_LE(static_cast<std::size_t>(side) * side, kMaxCells);
  auto map = make_map(side, side);
  for (int y = 0; y < side; y += 2) {
    for (int x = 0; x < side; x += 2) occupy(*map, x, y);
  }
  map->update_layers();
  const ComplexityTerms t = Meter{}(*map, {1.5, 1.5, 0}, {side - 0.5, side - 0.5, 0});
  EXPECT_EQ(t.num_obstacles, (side / 2) * (side / 2));
  EXPECT_GT(t.num_obstacles, static_cast<int>(kMaxObstacles));
  EXPECT_FALSE(t.spacing_measured);
  EXPECT_DOUBLE_EQ(t.avg_distance_current, t.avg_distance_expected);
  EXPECT_GT(t.complexity, 0.0);
}

TEST(Complexity, TooLittleScratchFindsNothingAndTouchesNothing) {
  auto map = make_map(10, 10);
  occupy(*map, 3, 3);
  occupy(*map, 6, 6);
  map->update_layers();
  ObstacleObjects objects;
  std::vector<std::uint8_t> mark(10, 7);
  std::vector<std::int32_t> queue(100);
  objects.find(*map, mark, queue);
  EXPECT_EQ(objects.count(), 0);
  EXPECT_EQ(mark, std::vector<std::uint8_t>(10, 7));
}

TEST(Complexity, GrowsWithObstaclesAndGoalDistance) {
  auto map = make_map(30, 30);
  for (int x = 5; x < 25; x += 4) occupy(*map, x, 15);
  map->update_layers();
  Meter meter;
  const double few = meter(*map, {1, 1, 0}, {28, 28, 0}).complexity;
  const double nearer = meter(*map, {1, 1, 0}, {10, 10, 0}).complexity;
  for (int y = 5; y < 25; y += 4) occupy(*map, 15, y);
  map->update_layers();
  const double more = meter(*map, {1, 1, 0}, {28, 28, 0}).complexity;
  EXPECT_GT(few, nearer);
  EXPECT_GT(more, few);
}

TEST(Complexity, TheWindowGrowsWithEachObstacleIdentified) {
  // The same known area, start and goal; posts on a 4 m lattice identified
  // row by row, as a flight would: every new row raises W.
  auto map = make_map(60, 60);
  map->update_layers();
  Meter meter;
  int last = 0;
  for (int y = 2; y < 60; y += 4) {
    for (int x = 2; x < 60; x += 4) occupy(*map, x, y);
    map->update_layers();
    const ComplexityTerms t = meter(*map, {1, 1, 0}, {59, 59, 0});
    EXPECT_DOUBLE_EQ(t.environment_size, 3600.0);
    const int w = stability_window(t.complexity, 1.0, 1, 100000);
    EXPECT_GT(w, last) << "row at y = " << y << ", " << t.num_obstacles << " obstacles";
    last = w;
  }
}

TEST(Complexity, WindowIsScaledRoundedAndClamped) {
  EXPECT_EQ(stability_window(123.4, 1.0, 10, 500), 123);
  EXPECT_EQ(stability_window(123.4, 0.2, 10, 500), 25);
  EXPECT_EQ(stability_window(3.0, 1.0, 10, 500), 10);
  EXPECT_EQ(stability_window(1e12, 1.0, 10, 500), 500);
  EXPECT_EQ(stability_window(std::nan(""), 1.0, 10, 500), 10);
  EXPECT_EQ(stability_window(-5.0, 1.0, 10, 500), 10);
}

}  // namespace dqp
