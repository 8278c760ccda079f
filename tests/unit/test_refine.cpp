#include <gtest/gtest.h>

#include <cmath>

#include <dqp/rng.hpp>
#include <dqp/trajectory/refine.hpp>
#include "test_helpers.hpp"

namespace dqp {

using test::make_map;
using test::occupy;

namespace {

Polyline line(std::initializer_list<Vec3> pts) {
  Polyline p;
  for (const Vec3& v : pts) EXPECT_TRUE(p.push_back(v));
  return p;
}

// Cell centres from `from` through each turn in turn, one axis at a time.
Polyline grid_walk(const GridMap& map, CellCoord from, std::initializer_list<CellCoord> turns) {
  Polyline p;
  EXPECT_TRUE(p.push_back(map.cell_center(from)));
  for (const CellCoord& to : turns) {
    while (from.x != to.x) { from.x += to.x > from.x ? 1 : -1; EXPECT_TRUE(p.push_back(map.cell_center(from))); }
    while (from.y != to.y) { from.y += to.y > from.y ? 1 : -1; EXPECT_TRUE(p.push_back(map.cell_center(from))); }
  }
  return p;
}

}  // namespace

TEST(CubicSpline, PassesThroughKnotsWithContinuousFirstAndSecondDerivatives) {
  const Polyline knots = line({{0, 0, 0}, {2, 1, 0}, {3, 4, 1}, {6, 4, 0}, {7, 0, 2}});
  auto spline = std::make_unique<CubicSpline>();
  ASSERT_TRUE(spline->fit(knots));
  ASSERT_EQ(spline->intervals(), 4u);
  for (std::size_t i = 0; i < spline->intervals(); ++i) {
    EXPECT_TRUE(spline->eval(i, 0.0).isApprox(knots[i], 1e-12));
    EXPECT_TRUE(spline->eval(i, spline->interval_length(i)).isApprox(knots[i + 1], 1e-12));
  }
  for (std::size_t i = 0; i + 1 < spline->intervals(); ++i) {
    Vec3 l1, l2, r1, r2;
    spline->eval(i, spline->interval_length(i), &l1, &l2);
    spline->eval(i + 1, 0.0, &r1, &r2);
    EXPECT_LT((l1 - r1).norm(), 1e-9) << "first derivative jumps at knot " << i + 1;
    EXPECT_LT((l2 - r2).norm(), 1e-9) << "second derivative jumps at knot " << i + 1;
  }
  Vec3 d1, d2;
  spline->eval(0, 0.0, &d1, &d2);
  EXPECT_LT(d2.norm(), 1e-12);  // natural end
}

TEST(CubicSpline, RejectsRepeatedKnots) {
  auto spline = std::make_unique<CubicSpline>();
  EXPECT_FALSE(spline->fit(line({{0, 0, 0}, {0, 0, 0}, {1, 0, 0}})));
  EXPECT_FALSE(spline->fit(line({{0, 0, 0}})));
}

TEST(Prune, StaircaseInFreeSpaceBecomesOneSegment) {
  auto map = make_map(12, 12);
  map->update_layers();
  auto refiner = std::make_unique<PathRefiner>();
  Polyline out;
  ASSERT_EQ(refiner->prune(*map, grid_walk(*map, {1, 1, 0}, {{10, 8, 0}}), RefineParams{}, out), Status::kOk);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].isApprox(map->cell_center({1, 1, 0})));
  EXPECT_TRUE(out[1].isApprox(map->cell_center({10, 8, 0})));
}

TEST(Prune, KeepsTheCornerAroundAnObstacle) {
  auto map = make_map(12, 12);
  for (int y = 0; y <= 8; ++y) occupy(*map, 5, y);  // wall x in [5,6), y in [0,9)
  map->update_layers();
  // Up the left side, over the top, down the right side.
  Polyline raw;
  for (int y = 1; y <= 10; ++y) EXPECT_TRUE(raw.push_back(map->cell_center({2, y, 0})));
  for (int x = 3; x <= 9; ++x) EXPECT_TRUE(raw.push_back(map->cell_center({x, 10, 0})));
  for (int y = 9; y >= 1; --y) EXPECT_TRUE(raw.push_back(map->cell_center({9, y, 0})));
  map->set_risk_weight(0.0);
  RefineParams params;
  auto refiner = std::make_unique<PathRefiner>();
  Polyline out;
  ASSERT_EQ(refiner->prune(*map, raw, params, out), Status::kOk);
  ASSERT_GE(out.size(), 3u);
  EXPECT_LT(out.size(), raw.size() / 3);
  for (std::size_t i = 1; i < out.size(); ++i) {
    EXPECT_TRUE(map->segment_clear(out[i - 1], out[i], map->safety().robot_radius + params.prune_margin_m));
  }
  EXPECT_LT(polyline_length(out), polyline_length(raw));
}

// Algorithm 2 keeps probing past a blocked shortcut: eight blocked ones in a
// row (nodes 2..9 behind a wall) do not stop it from finding node 10.
TEST(Prune, FindsAShortcutPastEightBlockedOnes) {
  auto map = make_map(14, 20, 1, 1.0, 0.2, 0.3);
  for (int y = 2; y <= 16; ++y) occupy(*map, 5, y);  // wall x in [5,6), y in [2,17)
  map->update_layers();
  map->set_risk_weight(0.0);
  // Up the wall's left side, over its top, down its right side to below its foot.
  Polyline raw = line({{3.5, 2.5, 0}, {3.5, 17.5, 0}, {6.5, 17.5, 0}, {6.5, 15.5, 0}, {6.5, 13.5, 0}, {6.5, 11.5, 0},
                       {6.5, 9.5, 0}, {6.5, 7.5, 0}, {6.5, 5.5, 0}, {6.5, 3.5, 0}, {6.5, 0.5, 0}, {10.5, 0.5, 0}});
  const double radius = map->safety().robot_radius;
  for (std::size_t k = 2; k <= 9; ++k) ASSERT_FALSE(map->segment_clear(raw[0], raw[k], radius)) << k;
  ASSERT_TRUE(map->segment_clear(raw[0], raw[10], radius));
  auto refiner = std::make_unique<PathRefiner>();
  Polyline out;
  ASSERT_EQ(refiner->prune(*map, raw, RefineParams{}, out), Status::kOk);
  ASSERT_GE(out.size(), 2u);
  EXPECT_TRUE(out[1].isApprox(raw[10]) || out[1].isApprox(raw[11])) << out[1].transpose();
  EXPECT_LT(polyline_length(out), 9.0);
}

// Algorithm 2 probes every later node (paper mode); the default look-ahead
// gives up after 8 blocked shortcuts in a row.
TEST(Prune, PaperModeProbesEveryLaterNode) {
  auto map = make_map(14, 20, 1, 1.0, 0.2, 0.3);
  for (int y = 2; y <= 16; ++y) occupy(*map, 5, y);
  map->update_layers();
  map->set_risk_weight(0.0);
  // Twelve blocked nodes down the wall's right side before the one in sight.
  Polyline raw = line({{3.5, 2.5, 0}, {3.5, 17.5, 0}, {6.5, 17.5, 0}, {6.5, 16.5, 0}, {6.5, 15.5, 0}, {6.5, 14.5, 0},
                       {6.5, 13.5, 0}, {6.5, 12.5, 0}, {6.5, 11.5, 0}, {6.5, 10.5, 0}, {6.5, 9.5, 0}, {6.5, 8.5, 0},
                       {6.5, 7.5, 0}, {6.5, 6.5, 0}, {6.5, 5.5, 0}, {6.5, 4.5, 0}, {6.5, 0.5, 0}, {10.5, 0.5, 0}});
  const double radius = map->safety().robot_radius;
  ASSERT_TRUE(map->segment_clear(raw[0], raw[16], radius));
  ASSERT_FALSE(map->segment_clear(raw[0], raw[15], radius));
  auto refiner = std::make_unique<PathRefiner>();
  Polyline paper, bounded;
  ASSERT_EQ(refiner->prune(*map, raw, RefineParams::paper(), paper), Status::kOk);
  ASSERT_EQ(refiner->prune(*map, raw, RefineParams{}, bounded), Status::kOk);
  ASSERT_GE(paper.size(), 2u);
  EXPECT_TRUE(paper[1].isApprox(raw[16]) || paper[1].isApprox(raw[17])) << paper[1].transpose();
  EXPECT_GT(polyline_length(bounded), polyline_length(paper) + 5.0);
}

TEST(Refine, TightensToNearTheShortestPathAndNeverCollides) {
  auto map = make_map(40, 20, 1, 0.5, 0.4, 1.0);   // 20 m x 10 m
  for (int y = 0; y < 14; ++y) occupy(*map, 20, y);  // wall x in [10, 10.5), y in [0, 7)
  map->update_layers();
  // A wasteful raw path: up to the top edge, across, back down.
  const Polyline raw = grid_walk(*map, {4, 4, 0}, {{4, 19, 0}, {36, 19, 0}, {36, 4, 0}});
  map->set_risk_weight(0.0);
  RefineParams params;
  auto refiner = std::make_unique<PathRefiner>();
  auto pruned = std::make_unique<Polyline>();
  auto traj = std::make_unique<Trajectory>();
  RefineReport report;
  ASSERT_EQ(refiner->refine(*map, raw, params, *pruned, *traj, report), Status::kOk);
  // Any path with clearance 0.4 crosses x = 10 and x = 10.5 at y >= 7.4.
  const Vec3 s = raw[0], g = raw.back();
  const Vec3 left(10.0, 7.4, 0), right(10.5, 7.4, 0);
  const double lower_bound = (left - s).norm() + (right - left).norm() + (g - right).norm();
  EXPECT_GE(report.pruned_length_m, lower_bound);
  EXPECT_LT(report.pruned_length_m, lower_bound * 1.03);
  EXPECT_LT(report.path_length_m, lower_bound * 1.05);
  EXPECT_LT(report.path_length_m, report.raw_length_m * 0.8);
  for (std::size_t k = 1; k < traj->size(); ++k) {
    ASSERT_TRUE(map->segment_clear((*traj)[k - 1].position, (*traj)[k].position, 0.4)) << "sample " << k;
    if (k + 1 < traj->size()) {  // the goal closes the last, shorter or longer, step
      EXPECT_NEAR((*traj)[k].s - (*traj)[k - 1].s, params.sample_spacing_m, 1e-6);
    }
  }
  EXPECT_TRUE(traj->front().position.isApprox(s));
  EXPECT_TRUE(traj->back().position.isApprox(g));
}

// A grid path around a block's two lower corners turns a cell's diagonal
// away from each: a greedy prune keeps those turns (from either neighbour the
// next leg is out of sight); the tightening cuts them down onto the corners.
TEST(Refine, TighteningCutsTheCornersAGreedyPruneKeeps) {
  auto map = make_map(26, 28, 1, 0.5, 0.4, 1.0);  // 13 m x 14 m
  for (int y = 8; y < 28; ++y)
    for (int x = 8; x < 16; ++x) occupy(*map, x, y);  // block x in [4, 8), y in [4, 14): up to the top edge
  map->update_layers();
  map->set_risk_weight(0.0);
  const Polyline raw = grid_walk(*map, {6, 20, 0}, {{6, 6, 0}, {17, 6, 0}, {17, 20, 0}});
  RefineParams params;
  auto refiner = std::make_unique<PathRefiner>();
  auto pruned = std::make_unique<Polyline>();
  auto traj = std::make_unique<Trajectory>();
  RefineReport report;
  ASSERT_EQ(refiner->refine(*map, raw, params, *pruned, *traj, report), Status::kOk);
  // Below the block every point of a path with this clearance has y <= 4 - r,
  // so it passes x = 4 and x = 8 there. Without the cuts the tightening stops
  // about 6 % over this bound.
  const double r = map->safety().robot_radius + params.prune_margin_m;
  const Vec3 s = raw[0], g = raw.back();
  const Vec3 left(4.0, 4.0 - r, 0), right(8.0, 4.0 - r, 0);
  const double lower_bound = (left - s).norm() + (right - left).norm() + (g - right).norm();
  EXPECT_GE(report.pruned_length_m, lower_bound);
  EXPECT_LT(report.pruned_length_m, lower_bound * 1.04);
  for (std::size_t k = 1; k < pruned->size(); ++k)
    EXPECT_TRUE(map->segment_clear((*pruned)[k - 1], (*pruned)[k], r)) << "edge " << k;
}

// Along a densified L (east, then north) a wall hides the second leg from the
// start beyond y = 4: the tightening's prune keeps the last node in sight
// there, found by halving the leg, not the corner.
TEST(Prune, ADensifiedLegIsSearchedForItsLastNodeInSight) {
  auto map = make_map(12, 12);
  for (int y = 4; y < 12; ++y) occupy(*map, 6, y);  // wall x in [6, 7), y in [4, 12)
  map->update_layers();
  map->set_risk_weight(0.0);
  Polyline in;
  StaticVector<int, 64> leg_end;
  for (int k = 0; k <= 16; ++k) EXPECT_TRUE(in.push_back(Vec3(1.0 + 0.5 * k, 1.0, 0)));  // corner: index 16
  for (int k = 1; k <= 16; ++k) EXPECT_TRUE(in.push_back(Vec3(9.0, 1.0 + 0.5 * k, 0)));  // end: index 32
  for (int j = 0; j < 33; ++j) EXPECT_TRUE(leg_end.push_back(j < 16 ? 16 : 32));
  auto refiner = std::make_unique<PathRefiner>();
  Polyline out;
  ASSERT_EQ(refiner->prune(*map, in, leg_end.data(), RefineParams{}, out), Status::kOk);
  ASSERT_GE(out.size(), 3u);
  // (9, 4) clears the wall's corner (7, 4) by 0.70 m, (9, 4.5) by 0.35 m: less than 0.45.
  EXPECT_TRUE(out[1].isApprox(Vec3(9.0, 4.0, 0))) << out[1].transpose();
  EXPECT_TRUE(out.back().isApprox(in.back()));
}

// The pruning's question, answered with the risk counted only as far as
// needed, is always segment_cost <= bound: on random segments of cluttered
// 2D and 3D maps, with bounds at, just around and far from the cost.
TEST(Prune, CostBoundAgreesWithTheWholeCost) {
  for (const int nz : {1, 4}) {
    auto map = make_map(30, 30, nz, 0.5, 0.4, 1.0);
    Rng rng(7);
    test::scatter_boxes(*map, rng, 25, {1, 1, 0}, {28, 28, nz - 1});
    map->set_risk_weight(0.25);
    int yes = 0, no = 0;
    for (int k = 0; k < 2000; ++k) {
      auto point = [&] {
        return Vec3(15.0 * rng.uniform(), 15.0 * rng.uniform(), nz > 1 ? 2.0 * rng.uniform() : 0.0);
      };
      const Vec3 a = point(), b = point();
      const double cost = PathRefiner::segment_cost(*map, a, b);
      const double len = (b - a).norm();
      for (const double bound : {cost, std::nextafter(cost, 0.0), std::nextafter(cost, 1e9), len, 0.5 * (len + cost),
                                 len + 0.9 * (cost - len), 2.0 * cost}) {
        const bool expected = cost <= bound;
        ASSERT_EQ(PathRefiner::segment_cost_at_most(*map, a, b, bound), expected) << nz << " " << k << " " << bound;
        (expected ? yes : no) += 1;
      }
    }
    EXPECT_GT(yes, 1000) << nz;
    EXPECT_GT(no, 1000) << nz;
  }
}

TEST(Refine, RandomMapsNeverYieldACollidingTrajectory) {
  auto map = make_map(30, 30, 1, 0.5, 0.4, 1.0);
  auto refiner = std::make_unique<PathRefiner>();
  auto pruned = std::make_unique<Polyline>();
  auto traj = std::make_unique<Trajectory>();
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    map->fill(CellState::kFree);
    Rng rng(seed);
    test::scatter_boxes(*map, rng, 25, {1, 1, 0}, {28, 28, 0});
    const Polyline raw = test::bfs_path(*map, {1, 1, 0}, {28, 28, 0});
    if (raw.empty()) continue;  // this map has no way through
    RefineReport report;
    ASSERT_EQ(refiner->refine(*map, raw, RefineParams{}, *pruned, *traj, report), Status::kOk) << seed;
    for (std::size_t k = 1; k < traj->size(); ++k) {
      ASSERT_TRUE(map->segment_clear((*traj)[k - 1].position, (*traj)[k].position, 0.4)) << seed;
    }
    ++checked;
  }
  EXPECT_GT(checked, 20);
}

TEST(Refine, RiskZoneKeepsADetourThatIsCheaperThanTheShortcut) {
  // A post half a metre beside the straight line: the shortcut is legal (0.5 m
  // > radius 0.4) but runs through the 1 m risk zone. With a heavy risk weight
  // the refiner keeps the raw path's detour; with none it takes the shortcut.
  auto map = make_map(40, 20, 1, 0.5, 0.4, 1.0);
  occupy(*map, 20, 12);  // post [10, 10.5) x [6, 6.5)
  map->update_layers();
  Polyline raw = line({{1.0, 5.5, 0}, {7.0, 5.5, 0}, {8.5, 3.5, 0}, {12.0, 3.5, 0}, {13.5, 5.5, 0}, {19.0, 5.5, 0}});
  auto refiner = std::make_unique<PathRefiner>();
  auto pruned = std::make_unique<Polyline>();
  auto traj = std::make_unique<Trajectory>();
  auto min_clearance = [&]() {
    double m = 1e9;
    for (const auto& t : *traj) m = std::min(m, map->point_clearance(t.position, 5.0));
    return m;
  };
  map->set_risk_weight(0.0);
  RefineReport report;
  ASSERT_EQ(refiner->refine(*map, raw, RefineParams{}, *pruned, *traj, report), Status::kOk);
  EXPECT_EQ(pruned->size(), 2u);
  EXPECT_LT(min_clearance(), 1.0);
  map->set_risk_weight(5.0);
  ASSERT_EQ(refiner->refine(*map, raw, RefineParams{}, *pruned, *traj, report), Status::kOk);
  EXPECT_GT(pruned->size(), 2u);
  EXPECT_GE(min_clearance(), 0.9);
  // Paper mode prunes by line of sight alone: the risk weight refuses nothing.
  ASSERT_EQ(refiner->refine(*map, raw, RefineParams::paper(), *pruned, *traj, report), Status::kOk);
  EXPECT_EQ(pruned->size(), 2u);
}

}  // namespace dqp
