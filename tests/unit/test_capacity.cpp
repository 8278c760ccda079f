// The maps each board file says its board must hold (holds.map_2d,
// holds.map_3d): configured at this build's capacity and planned across,
// round a wall, so the capacity is shown to be enough for real, not only by
// arithmetic.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include <dqp/planners/astar.hpp>
#include <dqp/board.hpp>
#include <dqp/capacity.hpp>
#include <dqp/planners/planning.hpp>
#include "test_helpers.hpp"

namespace dqp {
namespace {

struct MapSize {
  double w = 0, h = 0, d = 0, cell = 0;
};

MapSize parse_size(const char* text) {
  MapSize s;
  char tail = 0;
  if (std::sscanf(text, "%lfx%lfx%lf@%lf%c", &s.w, &s.h, &s.d, &s.cell, &tail) == 4) return s;
  s.d = 0;
  if (std::sscanf(text, "%lfx%lf@%lf%c", &s.w, &s.h, &s.cell, &tail) == 3) return s;
  ADD_FAILURE() << "board file: '" << text << "' is not WxH@CELL or WxHxD@CELL";
  return s;
}

void plan_across(const char* required) {
  const MapSize s = parse_size(required);
  ASSERT_GT(s.cell, 0.0);
  const int nx = static_cast<int>(std::lround(s.w / s.cell)), ny = static_cast<int>(std::lround(s.h / s.cell));
  const int nz = s.d > 0 ? static_cast<int>(std::lround(s.d / s.cell)) : 1;
  std::printf("board %s holds %s: %d x %d x %d = %d cells of %zu\n", board::kName, required, nx, ny, nz, nx * ny * nz,
              kMaxCells);
  ASSERT_LE(static_cast<std::size_t>(nx) * ny * nz, kMaxCells) << board::kName << " cannot hold " << required;
  auto map = test::make_map(nx, ny, nz, s.cell);
  ASSERT_NE(map, nullptr) << "the map " << required << " does not configure";
  // A wall across the middle, open at its far end: the path must go round it.
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny * 4 / 5; ++y) test::occupy(*map, nx / 2, y, z);
  map->update_layers();
  auto astar = std::make_unique<AStarPlanner>();
  auto refiner = std::make_unique<PathRefiner>();
  auto out = std::make_unique<PlanOutput>();
  const double z = nz > 1 ? s.d / 2 : 0.0;
  const Vec3 start(2.0, 2.0, z), goal(s.w - 2.0, 2.0, z);
  ASSERT_EQ(plan_path(*astar, *refiner, *map, start, goal, 1, RefineParams{}, *out), Status::kOk);
  EXPECT_GT(polyline_length(out->pruned), s.h * 0.8 * 2 - 4.0);  // up the wall and down again
}

TEST(Capacity, TheBoardHoldsItsRequired2dMap) { plan_across(board::kHOLDS_MAP_2D); }
TEST(Capacity, TheBoardHoldsItsRequired3dMap) { plan_across(board::kHOLDS_MAP_3D); }

}  // namespace
}  // namespace dqp
