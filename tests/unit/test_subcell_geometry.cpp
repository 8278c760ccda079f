// The obstacle geometry below the cell size (GridMap's 16 x 16 sub-cell
// masks): every clearance measure is checked against a brute-force distance
// to the marked sub-cells, taken straight from the masks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <dqp/rng.hpp>
#include <dqp/map/scan.hpp>

#include "test_helpers.hpp"

namespace dqp {

namespace {

constexpr int kSub = GridMap::kSubCells;

struct SubBox {
  double x0, y0, x1, y1;
};

// Every marked sub-cell of the map as a box, straight from the masks.
std::vector<SubBox> marked_sub_cells(const GridMap& map) {
  const GridGeometry& g = map.geometry();
  const double s = g.resolution / kSub;
  std::vector<SubBox> out;
  for (int i = 0; i < map.cell_count(); ++i) {
    if (map.state(i) != CellState::kOccupied) continue;
    const CellCoord c = map.coord(i);
    for (int j = 0; j < kSub; ++j)
      for (int b = 0; b < kSub; ++b) {
        if (!((map.mask(i).rows[j] >> b) & 1U)) continue;
        const double x0 = g.origin.x() + c.x * g.resolution + b * s, y0 = g.origin.y() + c.y * g.resolution + j * s;
        out.push_back({x0, y0, x0 + s, y0 + s});
      }
  }
  return out;
}

// Squared distance from p to the nearest of the boxes.
double brute_sqdist(const std::vector<SubBox>& boxes, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const SubBox& b : boxes) {
    const double dx = std::max({b.x0 - p.x(), 0.0, p.x() - b.x1});
    const double dy = std::max({b.y0 - p.y(), 0.0, p.y() - b.y1});
    best = std::min(best, dx * dx + dy * dy);
  }
  return best;
}

// A map with random LIDAR-like points and random boxes off the grid lines.
std::unique_ptr<GridMap> random_geometry_map(Rng& rng, double res, double radius, double risk) {
  auto map = test::make_map(29, 21, 1, res, radius, risk);
  for (int k = 0; k < 25; ++k) {
    const double x = rng.uniform(0, 29 * res);
    const double y = rng.uniform(0, 21 * res);
    map->add_obstacle_point(Vec3(x, y, 0));
  }
  for (int k = 0; k < 6; ++k) {
    const double x = rng.uniform(0, 29 * res);
    const double y = rng.uniform(0, 21 * res);
    const double w = rng.uniform(0.01, 2.0) * res;
    const double h = rng.uniform(0.01, 2.0) * res;
    map->add_obstacle_box(x, y, x + w, y + h);
  }
  map->update_layers();
  return map;
}

}  // namespace

TEST(SubCellGeometry, APointMarksOneSubCellAndItsCellStaysTraversableWhenTheRobotFits) {
  auto map = test::make_map(10, 10, 1, 1.0, 0.4, 1.0);
  ASSERT_EQ(map->add_obstacle_point(Vec3(4.9, 5.05, 0)), GridMap::Added::kCell);  // cell (4, 5), sub-cell (14, 0)
  EXPECT_EQ(map->add_obstacle_point(Vec3(4.91, 5.06, 0)), GridMap::Added::kNothing);  // same sub-cell
  EXPECT_EQ(map->add_obstacle_point(Vec3(4.99, 5.06, 0)), GridMap::Added::kSubCell);  // (15, 0): more of the same obstacle
  EXPECT_EQ(map->mask(map->index({4, 5, 0})).rows[0], 3U << 14);
  map->set_state({4, 5, 0}, CellState::kFree);
  ASSERT_EQ(map->add_obstacle_point(Vec3(4.9, 5.05, 0)), GridMap::Added::kCell);
  map->update_layers();
  const int cell = map->index({4, 5, 0});
  EXPECT_EQ(map->state(cell), CellState::kOccupied);
  EXPECT_EQ(map->mask(cell).rows[0], 1U << 14);
  for (int j = 1; j < kSub; ++j) EXPECT_EQ(map->mask(cell).rows[j], 0U);
  // The sub-cell is [4.875, 4.9375] x [5, 5.0625]: the centre (4.5, 5.5) is 0.576 m away.
  EXPECT_NEAR(map->clearance(cell), std::hypot(0.375, 0.4375), 1e-6);
  EXPECT_FALSE(map->forbidden(cell));
  map->set_state({4, 5, 0}, CellState::kOccupied);  // without geometry: the whole cell
  map->update_layers();
  EXPECT_EQ(map->clearance(cell), 0.0f);
  EXPECT_TRUE(map->forbidden(cell));
}

TEST(SubCellGeometry, ABoxMarksTheSubCellsItsInteriorOverlapsAndNothingBeyondAnAlignedEdge) {
  auto map = test::make_map(4, 4, 1, 1.0);
  map->add_obstacle_box(1.1, 1.0, 1.2, 2.0);  // x: 1.1/0.0625 = 17.6 -> sub-column 1 of cell 1 .. 3.2 -> 3
  const int cell = map->index({1, 1, 0});
  for (int j = 0; j < kSub; ++j) EXPECT_EQ(map->mask(cell).rows[j], 0b1110U) << j;
  EXPECT_EQ(map->state(map->index({1, 0, 0})), CellState::kFree);  // the box ends on the cell edges y = 1 and 2
  EXPECT_EQ(map->state(map->index({1, 2, 0})), CellState::kFree);
  EXPECT_EQ(map->occupied_count(), 1);
  map->add_obstacle_box(2.5, 2.5, 2.5, 3.0);  // no area: nothing
  map->add_obstacle_box(-5, -5, -4, -4);      // outside: nothing
  EXPECT_EQ(map->occupied_count(), 1);
  map->set_state({1, 1, 0}, CellState::kFree);  // a cell seen free loses its obstacle
  EXPECT_EQ(map->mask(cell).rows[5], 0U);
  EXPECT_EQ(map->occupied_count(), 0);
}

// The layers (rows of sub-cells, then columns) equal the distance to the
// nearest marked sub-cell, for grids from 0.1 to 1 m and windows up to the whole grid.
TEST(SubCellGeometry, LayersAndPointClearanceEqualTheBruteForceDistance) {
  Rng rng(5);
  for (const double res : {0.1, 0.25, 1.0})
    for (const double risk : {0.0, 1.0, 40.0}) {
      auto map = random_geometry_map(rng, res, 0.4, risk);
      const auto boxes = marked_sub_cells(*map);
      const double cap = std::max(0.4, risk) + res;
      for (int i = 0; i < map->cell_count(); ++i) {
        const double expected = std::min(std::sqrt(brute_sqdist(boxes, map->cell_center(i))), cap);
        ASSERT_NEAR(map->clearance(i), expected, 1e-5) << "cell " << i << " res " << res << " risk " << risk;
        if (expected < 0.4 - 1e-6) EXPECT_TRUE(map->forbidden(i)) << i;
        if (expected > 0.4 + 1e-6) EXPECT_FALSE(map->forbidden(i)) << i;
      }
      for (int k = 0; k < 120; ++k) {
        const double x = rng.uniform(-0.5, 29.5) * res;
        const double y = rng.uniform(-0.5, 21.5) * res;
        const Vec3 p(x, y, 0);
        ASSERT_NEAR(map->point_clearance(p, 5.0), std::min(std::sqrt(brute_sqdist(boxes, p)), 5.0), 1e-9);
      }
    }
}

// segment_clear is exact: a clear segment has no sample closer than the
// radius, a blocked one passes within the radius somewhere (found by sampling finely).
TEST(SubCellGeometry, SegmentClearAgreesWithFineSampling) {
  Rng rng(9);
  auto map = random_geometry_map(rng, 0.5, 0.4, 1.0);
  const auto boxes = marked_sub_cells(*map);
  int clear = 0, blocked = 0;
  for (int k = 0; k < 120; ++k) {
    Vec3 a, b;
    for (Vec3* p : {&a, &b}) {
      const double x = rng.uniform(0, 14.5);
      const double y = rng.uniform(0, 10.5);
      *p = Vec3(x, y, 0);
    }
    double least = std::numeric_limits<double>::infinity();
    constexpr int kSamples = 600;
    for (int t = 0; t <= kSamples; ++t) least = std::min(least, brute_sqdist(boxes, a + (b - a) * (t / double(kSamples))));
    least = std::sqrt(least);
    const double step = (b - a).norm() / kSamples;
    if (map->segment_clear(a, b, 0.4)) {
      ++clear;
      EXPECT_GE(least, 0.4 - 1e-9) << k;
    } else {
      ++blocked;
      EXPECT_LT(least, 0.4 + step) << k;
    }
  }
  EXPECT_GT(clear, 20);
  EXPECT_GT(blocked, 20);
}

// A planner's move is allowed exactly when the straight move keeps the radius.
TEST(SubCellGeometry, MovesAreClearExactlyWhenTheSegmentBetweenTheCentresIs) {
  Rng rng(3);
  auto map = random_geometry_map(rng, 0.5, 0.4, 1.0);
  int allowed = 0, refused = 0;
  for (int i = 0; i < map->cell_count(); ++i) {
    const CellCoord c = map->coord(i);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy) {
        if (dx == 0 && dy == 0) continue;
        const CellCoord n{c.x + dx, c.y + dy, 0};
        const bool expected = map->traversable(c) && map->traversable(n) &&
                              map->segment_clear(map->cell_center(c), map->cell_center(n), 0.4);
        ASSERT_EQ(map->move_clear(c, dx, dy), expected) << i << " " << dx << " " << dy;
        ++(expected ? allowed : refused);
      }
  }
  EXPECT_GT(allowed, 1000);
  EXPECT_GT(refused, 100);
  EXPECT_FALSE(map->move_clear({5, 5, 0}, 2, 0));  // not a move
}

// Obstacles that arrive scan by scan give the same layers as all at once.
TEST(SubCellGeometry, IncrementalUpdatesEqualOneUpdateOfEverything) {
  Rng rng(21);
  auto live = test::make_map(40, 30, 1, 0.25, 0.4, 1.0);
  auto once = test::make_map(40, 30, 1, 0.25, 0.4, 1.0);
  live->update_layers();
  for (int k = 0; k < 60; ++k) {
    const double x = rng.uniform(0, 10);
    const double y = rng.uniform(0, 7.5);
    const Vec3 p(x, y, 0);
    live->add_obstacle_point(p);
    once->add_obstacle_point(p);
    if (k % 7 == 0) live->update_layers();
  }
  live->update_layers();
  once->update_layers();
  for (int i = 0; i < live->cell_count(); ++i) {
    ASSERT_EQ(live->clearance(i), once->clearance(i)) << i;
    ASSERT_EQ(live->flags(i), once->flags(i)) << i;
  }
}

// A LIDAR return marks the sub-cell of the point it hit, not its whole cell.
TEST(SubCellGeometry, AScanReturnIsAPointObstacle) {
  auto map = test::make_map(20, 20, 1, 0.5, 0.4, 1.0);
  map->fill(CellState::kUnknown);
  auto scan = std::make_unique<Scan>();
  scan->origin = Vec3(2.0, 5.1, 0);
  scan->beams = 1;
  scan->ranges[0] = 3.3f;  // hits (5.3, 5.1): cell (10, 10), sub-cell (9, 3)
  EXPECT_EQ(integrate_scan(*map, *scan).new_occupied, 1);
  const int cell = map->index({10, 10, 0});
  EXPECT_EQ(map->mask(cell).rows[3], 1U << 9);
  EXPECT_NEAR(map->point_clearance(Vec3(5.3, 5.5, 0), 5.0), 5.5 - (5.0 + 4 * 0.03125), 1e-9);
}

// A snapshot holds what the map holds.
TEST(SubCellGeometry, ACopyKeepsTheGeometry) {
  Rng rng(8);
  auto map = random_geometry_map(rng, 0.25, 0.4, 1.0);
  auto copy = std::make_unique<GridMap>();
  *copy = *map;
  ASSERT_EQ(copy->cell_count(), map->cell_count());
  for (int i = 0; i < map->cell_count(); ++i) {
    ASSERT_EQ(copy->clearance(i), map->clearance(i));
    ASSERT_EQ(copy->flags(i), map->flags(i));
    for (int j = 0; j < kSub; ++j) ASSERT_EQ(copy->mask(i).rows[j], map->mask(i).rows[j]);
  }
  EXPECT_EQ(copy->point_clearance(Vec3(3, 3, 0), 5.0), map->point_clearance(Vec3(3, 3, 0), 5.0));
}

}  // namespace dqp
