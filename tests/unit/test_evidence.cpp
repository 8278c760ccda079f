// A map that changes its mind (GridMap's evidence, integrate_scan): what a
// scan frees, what it never touches, and how fast a cell that was an
// obstacle is given back.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include <dqp/map/grid_map.hpp>
#include <dqp/map/scan.hpp>

#include "test_helpers.hpp"

namespace dqp {
namespace {

// One beam along +x from (x0, 5.5): a return at `range`, or none (range_max).
std::unique_ptr<Scan> beam_east(double x0, double range, double range_max = 10.0) {
  auto s = std::make_unique<Scan>();
  s->origin = Vec3(x0, 5.5, 0);
  s->beams = 1;
  s->range_max = range_max;
  s->ranges[0] = static_cast<float>(range);
  return s;
}

CellState state_at(const GridMap& map, double x, double y) {
  CellCoord c;
  EXPECT_TRUE(map.world_to_cell(Vec3(x, y, 0), c));
  return map.state(map.index(c));
}

TEST(Evidence, ANewObstacleIsBelievedAtTheFirstReturn) {
  auto map = test::make_map(20, 11);
  // Seen free for long: the evidence at its lower clamp.
  for (int k = 0; k < 10; ++k) (void)integrate_scan(*map, *beam_east(0.5, 10.0));
  EXPECT_EQ(state_at(*map, 6.5, 5.5), CellState::kFree);
  const ScanUpdate u = integrate_scan(*map, *beam_east(0.5, 6.2));
  EXPECT_EQ(u.new_occupied, 1);
  EXPECT_EQ(state_at(*map, 6.5, 5.5), CellState::kOccupied);
}

TEST(Evidence, AWalkersCellsAreFreeAgainWithinFourScansOfItLeaving) {
  auto map = test::make_map(20, 11);
  for (int k = 0; k < 20; ++k) (void)integrate_scan(*map, *beam_east(0.5, 6.2));  // it stood there 2 s
  map->update_layers();
  CellCoord c;
  ASSERT_TRUE(map->world_to_cell(Vec3(6.5, 5.5, 0), c));
  const int i = map->index(c);
  ASSERT_EQ(map->state(i), CellState::kOccupied);
  EXPECT_EQ(map->evidence(i), GridMap::kEvidence.max);
  int scans = 0;
  int freed = 0;
  while (map->state(i) == CellState::kOccupied && scans < 10) {
    freed += integrate_scan(*map, *beam_east(0.5, 10.0)).freed;  // it left: the beam goes through
    ++scans;
  }
  EXPECT_EQ(scans, 4);
  EXPECT_EQ(freed, 1);
  // Its geometry went with it: nothing left in the cell, the layers know.
  for (GridMap::SubRow row : map->mask(i).rows) EXPECT_EQ(row, 0);
  EXPECT_GT(map->clearance(i), 0.0f);
  EXPECT_FALSE(map->forbidden(i));
}

TEST(Evidence, AReturnWinsOverABeamThroughTheSameCellInOneScan) {
  auto map = test::make_map(20, 11);
  // Two beams of one scan: one ends at 6.2 m, the other passes through that
  // cell to 9 m (the first beam comes after it in the scan, so order does not matter).
  auto s = std::make_unique<Scan>();
  s->origin = Vec3(0.5, 5.5, 0);
  s->beams = 2;
  s->angle_increment = 1e-9;
  s->range_max = 10.0;
  s->ranges[0] = 9.0f;
  s->ranges[1] = 6.2f;
  for (int k = 0; k < 2; ++k) (void)integrate_scan(*map, *s);
  // Two returns, no pass counted against them: at the clamp after two scans.
  EXPECT_EQ(map->evidence(map->index({6, 5, 0})), GridMap::kEvidence.max);
  for (int k = 0; k < 10; ++k) (void)integrate_scan(*map, *s);
  EXPECT_EQ(state_at(*map, 6.5, 5.5), CellState::kOccupied);
  EXPECT_EQ(state_at(*map, 9.3, 5.5), CellState::kOccupied);
}

TEST(Evidence, ABeamBesideAThinWallInItsCellSaysNothingAgainstIt) {
  auto map = test::make_map(20, 11);
  // A wall along the cell's east edge, x = 6.9, seen from the west (returns
  // mark the sub-cells there) ...
  auto wall = std::make_unique<Scan>();
  wall->origin = Vec3(0.5, 6.0, 0);
  wall->beams = 1;
  wall->range_max = 10.0;
  wall->ranges[0] = 6.4f;  // (6.9, 6.0): cell (6, 6)
  // ... and a beam along the wall, through the cell's west part (x = 6.2),
  // northward from (6.2, 1.5) to the range: it passes the cell, not the wall.
  auto along = std::make_unique<Scan>();
  along->origin = Vec3(6.2, 1.5, 0);
  along->beams = 1;
  along->yaw = M_PI / 2;
  along->range_max = 9.0;
  along->ranges[0] = 9.0f;
  (void)integrate_scan(*map, *wall);
  for (int k = 0; k < 10; ++k) (void)integrate_scan(*map, *along);
  EXPECT_EQ(map->state(map->index({6, 6, 0})), CellState::kOccupied);
  // A beam through the wall's own sub-cell does count against it.
  auto through = std::make_unique<Scan>();
  through->origin = Vec3(6.92, 1.5, 0);  // through sub-column 14, where the return is
  through->beams = 1;
  through->yaw = M_PI / 2;
  through->range_max = 9.0;
  through->ranges[0] = 9.0f;
  for (int k = 0; k < 3; ++k) (void)integrate_scan(*map, *through);
  EXPECT_EQ(map->state(map->index({6, 6, 0})), CellState::kFree);
}

TEST(Evidence, ABeamWithNoReturnFreesOnlyUpToTheSensorsRange) {
  auto map = test::make_map(30, 11);
  test::occupy(*map, 6, 5);   // within the 10 m range of a sensor at x = 0.5
  test::occupy(*map, 14, 5);  // beyond it
  map->update_layers();
  for (int k = 0; k < 8; ++k) (void)integrate_scan(*map, *beam_east(0.5, 10.0));
  EXPECT_EQ(map->state(map->index({6, 5, 0})), CellState::kFree);
  EXPECT_EQ(map->state(map->index({14, 5, 0})), CellState::kOccupied);
  EXPECT_EQ(map->state(map->index({10, 5, 0})), CellState::kFree);     // reached (10.5 m is the range's end cell)
  EXPECT_EQ(map->state(map->index({12, 5, 0})), CellState::kFree);     // the map was free there to begin with
  // And never beyond a return: a wall at 6.2 m keeps what is behind it.
  auto fresh = test::make_map(30, 11);
  fresh->fill(CellState::kUnknown);
  test::occupy(*fresh, 8, 5);
  for (int k = 0; k < 8; ++k) (void)integrate_scan(*fresh, *beam_east(0.5, 6.2));
  EXPECT_EQ(fresh->state(fresh->index({8, 5, 0})), CellState::kOccupied);
  EXPECT_EQ(fresh->state(fresh->index({7, 5, 0})), CellState::kUnknown);
}

TEST(Evidence, AWallLeftBehindBeyondTheRangeStaysInTheMap) {
  auto map = test::make_map(40, 11);
  map->fill(CellState::kUnknown);
  // The vehicle backs away west from a wall whose face is at x = 15.2, from
  // 2.7 m to 12.7 m, 0.2 m a scan: while the wall is within the 10 m range
  // the beam east returns from it, then it ends at the range, short of it.
  int beyond = 0;
  for (double x = 12.5; x >= 2.5 - 1e-9; x -= 0.2) {
    const double distance = 15.2 - x;
    beyond += distance >= 10.0;
    (void)integrate_scan(*map, *beam_east(x, distance < 10.0 ? distance : 10.0));
  }
  EXPECT_GT(beyond, 10);
  EXPECT_EQ(map->state(map->index({15, 5, 0})), CellState::kOccupied);
  EXPECT_EQ(map->state(map->index({12, 5, 0})), CellState::kFree);  // what the beams crossed
}

TEST(Evidence, NoiseAtAnObstacleDoesNotEraseIt) {
  auto map = test::make_map(20, 11);
  test::occupy(*map, 8, 5);  // a wall cell the sensor sees every scan
  map->update_layers();
  Rng rng(5);
  for (int k = 0; k < 200; ++k) {
    // Returns scattered +-0.3 m around the wall's face at 8.0 m, some beyond it.
    const double r = 7.5 + (rng.uniform() - 0.5) * 0.6;
    (void)integrate_scan(*map, *beam_east(0.5, r));
  }
  EXPECT_EQ(map->state(map->index({8, 5, 0})), CellState::kOccupied);
}

TEST(Evidence, ACellNoBeamReachesKeepsItsStateAndSnapshotsCarryTheEvidence) {
  auto map = test::make_map(20, 11);
  test::occupy(*map, 3, 2);
  for (int k = 0; k < 10; ++k) (void)integrate_scan(*map, *beam_east(0.5, 10.0));
  EXPECT_EQ(map->state(map->index({3, 2, 0})), CellState::kOccupied);
  EXPECT_EQ(map->evidence(map->index({3, 2, 0})), GridMap::kEvidence.max);
  auto copy = std::make_unique<GridMap>(*map);
  for (int i = 0; i < map->cell_count(); ++i) ASSERT_EQ(copy->evidence(i), map->evidence(i)) << i;
}

}  // namespace
}  // namespace dqp
