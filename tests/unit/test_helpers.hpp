#pragma once
// Small map builders shared by the unit tests.
#include <deque>
#include <memory>
#include <vector>

#include <dqp/geometry.hpp>
#include <dqp/map/grid_map.hpp>
#include <dqp/rng.hpp>

namespace dqp::test {

// GridMap is large (fixed capacity): tests keep it on the heap, outside core.
inline std::unique_ptr<GridMap> make_map(int nx, int ny, int nz = 1, double res = 1.0, double radius = 0.4,
                                         double risk = 1.0) {
  auto map = std::make_unique<GridMap>();
  GridGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.resolution = res;
  SafetyParams s;
  s.robot_radius = radius;
  s.risk_zone = risk;
  if (map->configure(g, s) != Status::kOk) return nullptr;
  map->fill(CellState::kFree);
  return map;
}

inline void occupy(GridMap& map, int x, int y, int z = 0) { map.set_state({x, y, z}, CellState::kOccupied); }

// The outline of the square [lo, hi] x [lo, hi] (cells), closed on every side,
// with its layers updated: whatever is inside is walled off.
inline void wall_box(GridMap& map, int lo, int hi) {
  for (int i = lo; i <= hi; ++i) {
    occupy(map, i, lo);
    occupy(map, i, hi);
    occupy(map, lo, i);
    occupy(map, hi, i);
  }
  map.update_layers();
}

// Random rectangles on a free map; the cells around `keep_a` and `keep_b` stay free.
inline void scatter_boxes(GridMap& map, Rng& rng, int boxes, const CellCoord& keep_a, const CellCoord& keep_b) {
  const GridGeometry& g = map.geometry();
  for (int b = 0; b < boxes; ++b) {
    const int w = 1 + static_cast<int>(rng.below(4));
    const int h = 1 + static_cast<int>(rng.below(4));
    const int x0 = static_cast<int>(rng.below(static_cast<std::uint32_t>(g.nx)));
    const int y0 = static_cast<int>(rng.below(static_cast<std::uint32_t>(g.ny)));
    for (int y = y0; y < y0 + h && y < g.ny; ++y) {
      for (int x = x0; x < x0 + w && x < g.nx; ++x) {
        auto near = [&](const CellCoord& k) { return std::abs(k.x - x) <= 1 && std::abs(k.y - y) <= 1; };
        if (near(keep_a) || near(keep_b)) continue;
        occupy(map, x, y);
      }
    }
  }
  map.update_layers();
}

// Shortest 4-connected path of cell centres over traversable cells (breadth
// first search, test-side reference); empty when there is none.
inline Polyline bfs_path(const GridMap& map, const CellCoord& a, const CellCoord& b) {
  std::vector<int> parent(static_cast<std::size_t>(map.cell_count()), -2);
  std::deque<int> open;
  Polyline path;
  if (!map.traversable(a) || !map.traversable(b)) return path;
  parent[map.index(a)] = -1;
  open.push_back(map.index(a));
  const int steps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  while (!open.empty()) {
    const int cur = open.front();
    open.pop_front();
    if (cur == map.index(b)) break;
    const CellCoord c = map.coord(cur);
    for (const auto& s : steps) {
      const CellCoord n{c.x + s[0], c.y + s[1], c.z + s[2]};
      if (!map.traversable(n) || parent[map.index(n)] != -2) continue;
      parent[map.index(n)] = cur;
      open.push_back(map.index(n));
    }
  }
  if (parent[map.index(b)] == -2) return path;
  std::vector<int> rev;
  for (int cur = map.index(b); cur != -1; cur = parent[cur]) rev.push_back(cur);
  for (auto it = rev.rbegin(); it != rev.rend(); ++it) EXPECT_TRUE(path.push_back(map.cell_center(*it)));
  return path;
}

}  // namespace dqp::test
