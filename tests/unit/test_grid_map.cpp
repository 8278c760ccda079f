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

using test::make_map;
using test::occupy;

TEST(GridMap, RejectsSizesBeyondCapacityOrNonsense) {
  auto map = std::make_unique<GridMap>();
  GridGeometry g;
  g.nx = static_cast<int>(kMaxCells);
  g.ny = 2;
  EXPECT_EQ(map->configure(g, {}), Status::kCapacityExceeded);
  g.ny = 1;
  EXPECT_EQ(map->configure(g, {}), Status::kOk);
  g.nx = 0;
  EXPECT_EQ(map->configure(g, {}), Status::kInvalidArgument);
  g.nx = 4;
  g.resolution = -1.0;
  EXPECT_EQ(map->configure(g, {}), Status::kInvalidArgument);
}

TEST(GridMap, WorldToCellAndBack) {
  auto map = make_map(10, 8, 1, 0.5);
  CellCoord c;
  ASSERT_TRUE(map->world_to_cell({1.26, 0.1, 7.0}, c));  // 2D: z ignored
  EXPECT_EQ(c, (CellCoord{2, 0, 0}));
  EXPECT_TRUE(map->cell_center(c).isApprox(Vec3(1.25, 0.25, 0.0)));
  EXPECT_FALSE(map->world_to_cell({5.0, 1.0, 0.0}, c));   // x == 5 is the outer edge
  EXPECT_FALSE(map->world_to_cell({-0.01, 1.0, 0.0}, c));
  EXPECT_FALSE(map->world_to_cell({NAN, 1.0, 0.0}, c));
}

TEST(GridMap, ClearanceIsExactDistanceToOccupiedCells) {
  auto map = make_map(9, 9, 1, 1.0, 0.6, 1.2);
  occupy(*map, 4, 4);
  map->update_layers();
  EXPECT_FLOAT_EQ(map->clearance(map->index({4, 4, 0})), 0.0f);
  EXPECT_FLOAT_EQ(map->clearance(map->index({5, 4, 0})), 0.5f);                         // face neighbour
  EXPECT_NEAR(map->clearance(map->index({5, 5, 0})), std::sqrt(0.5), 1e-6);             // corner neighbour
  EXPECT_FLOAT_EQ(map->clearance(map->index({6, 4, 0})), 1.5f);
  EXPECT_TRUE(map->forbidden(map->index({5, 4, 0})));   // 0.5 < radius 0.6
  EXPECT_FALSE(map->forbidden(map->index({5, 5, 0})));  // 0.707 >= 0.6 ...
  EXPECT_TRUE(map->risky(map->index({5, 5, 0})));       // ... but inside the 1.2 m risk zone
  EXPECT_FALSE(map->risky(map->index({6, 4, 0})));
  EXPECT_NEAR(map->point_clearance({4.5, 6.0, 0.0}, 5.0), 1.0, 1e-12);
  EXPECT_NEAR(map->point_clearance({6.0, 6.0, 0.0}, 5.0), std::sqrt(2.0), 1e-12);
}

// Forbidden means closer than the robot radius: a cell centre exactly the
// radius from an obstacle is traversable (risky, inside the risk zone).
TEST(GridMap, ACellCentreExactlyTheRadiusAwayIsNotForbidden) {
  auto map = make_map(12, 12, 1, 1.0, 1.5, 2.0);
  occupy(*map, 5, 5);  // x in [5, 6)
  map->update_layers();
  EXPECT_DOUBLE_EQ(map->clearance_at(map->cell_center({7, 5, 0})), 1.5);
  EXPECT_TRUE(map->traversable({7, 5, 0}));  // centre 7.5: 1.5 m from x = 6
  EXPECT_TRUE(map->traversable({3, 5, 0}));  // centre 3.5: 1.5 m from x = 5
  EXPECT_TRUE(map->risky(map->index({7, 5, 0})));
  EXPECT_FALSE(map->traversable({6, 5, 0}));  // 0.5 m
  EXPECT_FALSE(map->traversable({5, 6, 0}));  // 0.5 m above it
}

TEST(GridMap, LayersFollowIncrementalChanges) {
  auto map = make_map(20, 20);
  map->update_layers();
  EXPECT_TRUE(map->layers_current());
  occupy(*map, 10, 10);
  EXPECT_FALSE(map->layers_current());
  map->update_layers();
  EXPECT_TRUE(map->risky(map->index({11, 10, 0})));
  map->set_state({10, 10, 0}, CellState::kFree);
  map->update_layers();
  EXPECT_FALSE(map->risky(map->index({11, 10, 0})));
  EXPECT_EQ(map->occupied_count(), 0);
}

TEST(GridMap, SegmentClearIsExactNotSampled) {
  auto map = make_map(10, 10, 1, 1.0, 0.4);
  occupy(*map, 5, 5);  // box [5,6] x [5,6]
  map->update_layers();
  // Passes 0.3 m below the box: too close for radius 0.4.
  EXPECT_FALSE(map->segment_clear({1.0, 4.7, 0}, {9.0, 4.7, 0}, 0.4));
  // 0.45 m below: clear.
  EXPECT_TRUE(map->segment_clear({1.0, 4.55, 0}, {9.0, 4.55, 0}, 0.4));
  // A diagonal that grazes the corner (5,5) at 0.35 m.
  const double off = 0.35 * std::sqrt(2.0);
  EXPECT_FALSE(map->segment_clear({2.0, 8.0 - off, 0}, {8.0, 2.0 - off, 0}, 0.4));
  EXPECT_TRUE(map->segment_clear({2.0, 8.0 - 2 * off, 0}, {8.0, 2.0 - 2 * off, 0}, 0.4));
  // Leaving the map is never clear.
  EXPECT_FALSE(map->segment_clear({1.0, 1.0, 0}, {11.0, 1.0, 0}, 0.1));
}

// Squared distance from segment a-b to the square [x0,x1] x [y0,y1], by
// sampling-free brute force: 0 when it crosses the square, else the least of
// the ends' distances to the square and the corners' distances to the segment.
double brute_segment_square_sqdist(const Vec3& a, const Vec3& b, double x0, double y0, double x1, double y1) {
  auto point_square = [&](double px, double py) {
    const double dx = std::max({x0 - px, 0.0, px - x1}), dy = std::max({y0 - py, 0.0, py - y1});
    return dx * dx + dy * dy;
  };
  auto corner_segment = [&](double cx, double cy) {
    const double ux = b.x() - a.x(), uy = b.y() - a.y();
    const double len2 = ux * ux + uy * uy;
    const double t = len2 > 0.0 ? std::clamp(((cx - a.x()) * ux + (cy - a.y()) * uy) / len2, 0.0, 1.0) : 0.0;
    const double dx = a.x() + t * ux - cx, dy = a.y() + t * uy - cy;
    return dx * dx + dy * dy;
  };
  // Crossing: some point of the segment inside the square (the segment
  // clipped to the square's slab in x, then tested in y).
  double t0 = 0.0, t1 = 1.0;
  auto clip = [&](double p, double d, double lo, double hi) {
    if (d == 0.0) return p >= lo && p <= hi;
    double ta = (lo - p) / d, tb = (hi - p) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    return t0 <= t1;
  };
  if (clip(a.x(), b.x() - a.x(), x0, x1) && clip(a.y(), b.y() - a.y(), y0, y1)) return 0.0;
  return std::min({point_square(a.x(), a.y()), point_square(b.x(), b.y()), corner_segment(x0, y0),
                   corner_segment(x1, y0), corner_segment(x0, y1), corner_segment(x1, y1)});
}

TEST(GridMap, SegmentClearAgreesWithEverySubCellOfPartlyOccupiedCells) {
  // Obstacles smaller than a cell (LIDAR points), so the check must look
  // inside cells; segments of every direction passing near them.
  auto map = make_map(12, 12, 1, 1.0, 0.4);
  Rng rng(7);
  for (int k = 0; k < 40; ++k) map->add_obstacle_point({2.0 + 8.0 * rng.uniform(), 2.0 + 8.0 * rng.uniform(), 0.0});
  map->update_layers();
  const double s = 1.0 / GridMap::kSubCells;
  int blocked = 0, clear = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 a(0.5 + 11.0 * rng.uniform(), 0.5 + 11.0 * rng.uniform(), 0.0);
    const Vec3 b(0.5 + 11.0 * rng.uniform(), 0.5 + 11.0 * rng.uniform(), 0.0);
    const double radius = 0.05 + 0.6 * rng.uniform();
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < map->cell_count(); ++i) {
      if (map->state(i) != CellState::kOccupied) continue;
      const CellCoord c = map->coord(i);
      for (int j = 0; j < GridMap::kSubCells; ++j)
        for (int bit = 0; bit < GridMap::kSubCells; ++bit)
          if ((map->mask(i).rows[j] >> bit) & 1U)
            best = std::min(best, brute_segment_square_sqdist(a, b, c.x + bit * s, c.y + j * s, c.x + (bit + 1) * s,
                                                              c.y + (j + 1) * s));
    }
    const double r2 = radius * radius;
    if (std::fabs(best - r2) < 1e-9) continue;  // a tie within rounding says nothing
    const bool expected = best >= r2;
    EXPECT_EQ(map->segment_clear(a, b, radius), expected) << "segment " << a.transpose() << " -> " << b.transpose()
                                                         << " radius " << radius << " nearest " << std::sqrt(best);
    (expected ? clear : blocked) += 1;
  }
  // Both answers occur often enough for the comparison to mean something.
  EXPECT_GT(clear, 300);
  EXPECT_GT(blocked, 300);
}

TEST(GridMap, RiskLengthCountsOnlyTheRiskZone) {
  auto map = make_map(20, 10, 1, 0.5, 0.4, 1.0);
  for (int x = 8; x <= 11; ++x) occupy(*map, x, 4);  // wall piece x in [4,6), y in [2,2.5)
  map->update_layers();
  const double far = map->segment_risk_length({0.5, 4.75, 0}, {9.5, 4.75, 0});  // 2.25 m from it
  const double near = map->segment_risk_length({0.5, 3.0, 0}, {9.5, 3.0, 0});   // 0.5 m from it
  EXPECT_DOUBLE_EQ(far, 0.0);
  EXPECT_GT(near, 2.0);   // at least the wall's own length
  EXPECT_LT(near, 5.5);   // wall plus a metre either side, with interpolation slack
}

// `enough`: the count stops at the first sample past it, so a caller asking
// "more than this?" gets an answer without sampling the rest.
TEST(GridMap, RiskLengthStopsPastEnough) {
  auto map = make_map(20, 10, 1, 0.5, 0.4, 1.0);
  for (int x = 8; x <= 11; ++x) occupy(*map, x, 4);
  map->update_layers();
  const Vec3 a{0.5, 3.0, 0}, b{9.5, 3.0, 0};
  const double whole = map->segment_risk_length(a, b);
  const double step = (b - a).norm() / std::ceil((b - a).norm() / (0.25 * 0.5));
  EXPECT_EQ(map->segment_risk_length(a, b, whole), whole);  // not past it: the whole count
  const double stopped = map->segment_risk_length(a, b, 1.0);
  EXPECT_GT(stopped, 1.0);
  EXPECT_LE(stopped, 1.0 + step + 1e-12);  // one sample past it, no more
  EXPECT_LT(stopped, whole);
}

// The planar risk count inlines clearance_at: it must give the same bits as
// sampling clearance_at itself (the test's reference), near the edges too.
TEST(GridMap, PlanarRiskLengthIsClearanceAtSampled) {
  auto map = make_map(30, 20, 1, 0.5, 0.4, 1.0);
  Rng rng(3);
  test::scatter_boxes(*map, rng, 20, {1, 1, 0}, {28, 18, 0});
  int risky = 0;
  auto expect_sampled = [&](const Vec3& a, const Vec3& b) {
    const double len = (b - a).norm();
    const int steps = static_cast<int>(std::max(1.0, std::ceil(len / (0.25 * 0.5))));
    double expected = 0.0;
    for (int i = 0; i < steps; ++i)
      if (map->clearance_at(a + (b - a) * ((i + 0.5) / steps)) < 1.0) expected += len / steps;
    EXPECT_EQ(map->segment_risk_length(a, b), expected) << a.transpose() << " -> " << b.transpose();
    risky += expected > 0.0;
  };
  for (int k = 0; k < 500; ++k)
    expect_sampled({15.0 * rng.uniform(), 10.0 * rng.uniform(), 0.0}, {15.0 * rng.uniform(), 10.0 * rng.uniform(), 0.0});
  // Whole numbers of quarter cells long, where the count of samples has no
  // fraction to round up.
  for (int k = 0; k < 200; ++k) {
    const Vec3 a(0.125 * static_cast<int>(100 * rng.uniform()), 0.125 * static_cast<int>(80 * rng.uniform()), 0.0);
    expect_sampled(a, a + Vec3(k % 2 ? 0.0 : 0.125 * (1 + k % 37), k % 2 ? 0.125 * (1 + k % 29) : 0.0, 0.0));
  }
  EXPECT_GT(risky, 150);
}

// clearance_at against the plain bilinear blend of the cell centres' values
// (std::floor, clamped to the grid), at random points and at the centres and
// edges where the blend changes cells.
TEST(GridMap, ClearanceAtIsTheBlendOfTheCentresAround) {
  auto map = make_map(12, 9, 1, 0.5, 0.4, 1.0);
  Rng rng(11);
  test::scatter_boxes(*map, rng, 6, {1, 1, 0}, {10, 7, 0});
  auto axis = [](double v, int n, int& lo, int& hi, double& f) {
    const double fl = std::floor(v);
    lo = static_cast<int>(std::clamp(fl, 0.0, n - 1.0));
    f = lo == n - 1 ? 0.0 : std::clamp(v - fl, 0.0, 1.0);
    hi = std::min(lo + 1, n - 1);
  };
  auto reference = [&](const Vec3& p) {
    int x0, x1, y0, y1;
    double fx, fy;
    axis(p.x() / 0.5 - 0.5, 12, x0, x1, fx);
    axis(p.y() / 0.5 - 0.5, 9, y0, y1, fy);
    auto at = [&](int x, int y) { return static_cast<double>(map->clearance(map->index({x, y, 0}))); };
    const double low = at(x0, y0) * (1 - fx) + at(x1, y0) * fx, high = at(x0, y1) * (1 - fx) + at(x1, y1) * fx;
    return low * (1 - fy) + high * fy;
  };
  std::vector<Vec3> points;
  for (int k = 0; k < 400; ++k) points.emplace_back(-1.0 + 8.0 * rng.uniform(), -1.0 + 6.5 * rng.uniform(), 0.0);
  for (const double x : {-0.25, 0.0, 0.25, 0.5, 2.75, 5.25, 5.5, 5.75, 6.0})
    for (const double y : {-0.25, 0.0, 0.25, 1.0, 4.0, 4.25, 4.5, 4.75}) points.emplace_back(x, y, 0.0);
  for (const Vec3& p : points) EXPECT_EQ(map->clearance_at(p), reference(p)) << p.transpose();
}

// Far outside the grid (a hostile or broken caller) the interpolation holds
// to the nearest edge cell, with no overflow on the way.
TEST(GridMap, ClearanceFarOutsideTheGridIsTheEdgeCells) {
  auto map = make_map(8, 6, 1, 0.5, 0.4, 1.0);
  occupy(*map, 1, 4);
  map->update_layers();
  const int top_left = map->index({0, 5, 0}), bottom_right = map->index({7, 0, 0});
  EXPECT_EQ(map->clearance_at({-1e300, 1e300, 0}), static_cast<double>(map->clearance(top_left)));
  EXPECT_EQ(map->clearance_at({1e30, -1e18, 0}), static_cast<double>(map->clearance(bottom_right)));
  // Beyond the west edge every sample takes the edge column's values, as it
  // does a cell's width out (x = -0.25 m: the first column, weight 0).
  const double edge = map->segment_risk_length({-0.25, 0, 0}, {-0.25, 2.5, 0});
  EXPECT_GT(edge, 0.0);  // the column passes the obstacle's risk zone
  EXPECT_EQ(map->segment_risk_length({-1e300, 0, 0}, {-1e300, 2.5, 0}), edge);
}

TEST(GridMap, ThreeDimensionalClearanceUsesHeight) {
  auto map = make_map(6, 6, 6, 1.0, 0.4);
  occupy(*map, 2, 2, 0);
  map->update_layers();
  EXPECT_FLOAT_EQ(map->clearance(map->index({2, 2, 1})), 0.5f);
  EXPECT_FLOAT_EQ(map->clearance(map->index({2, 2, 3})), 2.0f);  // 2.5 m, saturated at risk zone + one cell
  EXPECT_NEAR(map->point_clearance({2.5, 2.5, 3.0}, 5.0), 2.0, 1e-12);
  EXPECT_TRUE(map->segment_clear({0.5, 2.5, 1.6}, {5.5, 2.5, 1.6}, 0.4));
  EXPECT_FALSE(map->segment_clear({0.5, 2.5, 0.5}, {5.5, 2.5, 0.5}, 0.4));
}

// The 3D layers (each layer's planar distance, then the least over the
// layers) give exactly the clearance of the search over the whole window
// cube, with whole cells and single sub-cells occupied.
TEST(GridMap, ThreeDimensionalLayersEqualTheFullWindowSearch) {
  Rng rng(12);
  for (const double risk : {0.0, 1.0, 3.0}) {
    auto map = test::make_map(17, 13, 9, 0.25, 0.4, risk);
    ASSERT_NE(map, nullptr);
    for (int k = 0; k < 12; ++k)
      map->set_state({static_cast<int>(rng.below(17)), static_cast<int>(rng.below(13)), static_cast<int>(rng.below(9))},
                     CellState::kOccupied);
    for (int k = 0; k < 12; ++k) {
      const double x = rng.uniform(0.0, 17 * 0.25), y = rng.uniform(0.0, 13 * 0.25), z = rng.uniform(0.0, 9 * 0.25);
      (void)map->add_obstacle_point({x, y, z});
    }
    map->update_layers();
    const double cap = std::max(0.4, risk) + 0.25;
    for (int i = 0; i < map->cell_count(); ++i) {
      const double full = std::min(map->point_clearance(map->cell_center(i), cap), cap);
      ASSERT_EQ(map->clearance(i), static_cast<float>(full)) << "cell " << i << " risk " << risk;
    }
  }
}

// Found by fuzz_scan: a safety distance whose square overflows a float
// clearance. Refused, like every value that is not finite.
TEST(GridMap, RefusesSafetyDistancesBeyondTheirLimit) {
  auto map = std::make_unique<GridMap>();
  GridGeometry g;
  g.nx = g.ny = 4;
  for (const double bad : {1e300, std::numeric_limits<double>::infinity(), std::nan(""), GridMap::kMaxSafetyDistance * 2}) {
    SafetyParams s;
    s.robot_radius = bad;
    EXPECT_EQ(map->configure(g, s), Status::kInvalidArgument) << bad;
    s = SafetyParams{};
    s.risk_zone = bad;
    EXPECT_EQ(map->configure(g, s), Status::kInvalidArgument) << bad;
  }
  g.origin = Vec3(1e12, 0, 0);
  EXPECT_EQ(map->configure(g, {}), Status::kInvalidArgument);
}

// The 2D layers (rows, then columns) give exactly the clearance of the search
// over the whole window, for windows from one cell to the whole grid.
TEST(GridMap, LayersEqualTheFullWindowSearch) {
  Rng rng(11);
  for (const double risk : {0.0, 1.0, 3.0, 40.0}) {
    auto map = test::make_map(37, 23, 1, 0.25, 0.4, risk);
    ASSERT_NE(map, nullptr);
    for (int k = 0; k < 40; ++k)
      map->set_state({static_cast<int>(rng.below(37)), static_cast<int>(rng.below(23)), 0}, CellState::kOccupied);
    map->update_layers();
    const double cap = std::max(0.4, risk) + 0.25;
    for (int i = 0; i < map->cell_count(); ++i) {
      const double full = std::min(map->point_clearance(map->cell_center(i), cap), cap);
      const double expected = map->state(i) == CellState::kOccupied ? 0.0 : full;
      ASSERT_EQ(map->clearance(i), static_cast<float>(expected)) << "cell " << i << " risk " << risk;
    }
  }
}

// Found by fuzz_scan: a scan from far outside the map (or from no finite
// place) overflowed a cell index. It adds nothing now.
TEST(GridMap, ScansFromOutsideTheMapAddNothing) {
  auto map = test::make_map(10, 10);
  ASSERT_NE(map, nullptr);
  map->fill(CellState::kUnknown);
  map->update_layers();
  auto scan = std::make_unique<Scan>();
  scan->beams = 4;
  scan->angle_increment = 1.5;
  for (int i = 0; i < 4; ++i) scan->ranges[i] = 3.0f;
  for (const Vec3& origin : {Vec3(-2.8e293, 5, 0), Vec3(5, 2e129, 0), Vec3(std::nan(""), 5, 0), Vec3(-0.5, 5, 0)}) {
    scan->origin = origin;
    const ScanUpdate u = integrate_scan(*map, *scan);
    EXPECT_EQ(u.new_free + u.new_occupied, 0);
  }
  scan->origin = Vec3(5, 5, 0);
  scan->yaw = std::nan("");
  EXPECT_EQ(integrate_scan(*map, *scan).new_free, 0);
  scan->yaw = 0.0;
  EXPECT_GT(integrate_scan(*map, *scan).new_free, 0);
}

namespace {

// Range along a beam from `from` to the nearest of some discs, or `none`.
double disc_range(const Vec3& from, double angle, const std::vector<Vec3>& discs, double radius, double none) {
  const double dx = std::cos(angle), dy = std::sin(angle);
  double best = none;
  for (const Vec3& c : discs) {
    const double ox = from.x() - c.x(), oy = from.y() - c.y();
    const double b = ox * dx + oy * dy, disc = b * b - (ox * ox + oy * oy - radius * radius);
    if (disc < 0.0) continue;
    const double t = -b - std::sqrt(disc);
    if (t > 0.0) best = std::min(best, t);
  }
  return best;
}

}  // namespace

// update_layers redoes only the cells within reach of a scan's changes; a
// map whose layers are redone whole (a new robot radius marks every cell)
// must come out the same, bit for bit: clearance, flags and moves, after
// every scan of noisy returns among discs, one of which moves away (so
// cells are freed too), at two resolutions and with and without a risk zone.
TEST(GridMap, CellByCellLayersEqualTheWholeMapsAfterEveryScan) {
  for (const double resolution : {0.5, 0.25}) {
    for (const double risk : {0.0, 1.0}) {
      Rng rng(7);
      const int n = static_cast<int>(20 / resolution);
      auto map = test::make_map(n, n, 1, resolution, 0.4, risk);
      ASSERT_NE(map, nullptr);
      map->fill(CellState::kUnknown);
      map->update_layers();
      std::vector<Vec3> discs;
      for (int d = 0; d < 12; ++d) discs.emplace_back(rng.uniform(2, 18), rng.uniform(2, 18), 0);
      auto scan = std::make_unique<Scan>();
      scan->beams = 360;
      scan->range_max = 8.0;
      scan->angle_min = -M_PI;
      scan->angle_increment = 2 * M_PI / 360;
      auto whole = std::make_unique<GridMap>();
      int freed = 0, grew = 0;
      for (int step = 0; step < 60; ++step) {
        discs[0].x() = 3.0 + 0.25 * step;  // walks away: its old cells are freed
        scan->origin = Vec3(rng.uniform(1, 19), rng.uniform(1, 19), 0);
        for (int i = 0; i < scan->beams; ++i) {
          const double range = disc_range(scan->origin, scan->angle_min + i * scan->angle_increment, discs, 0.6, 8.0);
          scan->ranges[i] = static_cast<float>(range < 8.0 ? range + rng.uniform(-0.05, 0.05) : 8.0);
        }
        const ScanUpdate u = integrate_scan(*map, *scan);
        freed += u.freed;
        grew += u.new_obstacle_points;
        *whole = *map;
        ASSERT_EQ(whole->set_robot_radius(0.4), Status::kOk);
        whole->update_layers();
        for (int i = 0; i < map->cell_count(); ++i) {
          ASSERT_EQ(map->clearance(i), whole->clearance(i)) << "cell " << i << " scan " << step << " at " << resolution;
          ASSERT_EQ(map->flags(i), whole->flags(i)) << "cell " << i << " scan " << step;
          ASSERT_EQ(map->clear_moves(i), whole->clear_moves(i)) << "cell " << i << " scan " << step;
        }
      }
      EXPECT_GT(freed, 0) << "no cell was freed: the removals went untested";
      EXPECT_GT(grew, 1000);
    }
  }
}

}  // namespace dqp
