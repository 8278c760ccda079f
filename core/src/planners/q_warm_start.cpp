#include <dqp/planners/q_warm_start.hpp>

#include <algorithm>

namespace dqp {

namespace {

bool same_geometry(const GridGeometry& a, const GridGeometry& b) {
  return a.nx == b.nx && a.ny == b.ny && a.nz == b.nz && a.resolution == b.resolution && a.origin == b.origin;
}

}  // namespace

void QWarmStart::remember(const GridMap& map, int goal) {
  valid_ = true;
  geometry_ = map.geometry();
  goal_ = goal;
  for (int cell = 0; cell < map.cell_count(); ++cell) flags_[cell] = map.flags(cell);
}

bool QWarmStart::possible(const GridMap& map, int goal) const {
  return valid_ && same_geometry(geometry_, map.geometry()) && goal_ == goal;
}

void QWarmStart::mark_changed(const GridMap& map, std::uint8_t* mark) const {
  const GridGeometry& g = map.geometry();
  std::fill(mark, mark + map.cell_count(), std::uint8_t{0});
  const int kz = map.is_3d() ? 1 : 0;
  for (int cell = 0; cell < map.cell_count(); ++cell) {
    if (map.flags(cell) == flags_[cell]) continue;
    const CellCoord c = map.coord(cell);
    for (int z = std::max(0, c.z - kz); z <= std::min(g.nz - 1, c.z + kz); ++z)
      for (int y = std::max(0, c.y - 1); y <= std::min(g.ny - 1, c.y + 1); ++y)
        for (int x = std::max(0, c.x - 1); x <= std::min(g.nx - 1, c.x + 1); ++x) mark[map.index({x, y, z})] = 1;
  }
}

}  // namespace dqp
