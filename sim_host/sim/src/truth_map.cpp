#include <dqp/sim/truth_map.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <dqp/host/input_error.hpp>

namespace dqp::sim {

bool TruthMap::inside(double x, double y) const {
  return x >= origin_x_ && y >= origin_y_ && x < origin_x_ + size_x() && y < origin_y_ + size_y();
}

bool TruthMap::blocked(double x, double y) const {
  if (!inside(x, y)) return true;
  const int px = static_cast<int>((x - origin_x_) / resolution_);
  const int py = static_cast<int>((y - origin_y_) / resolution_);
  return at(std::min(px, width_ - 1), std::min(py, height_ - 1)) == Truth::kOccupied;
}

double TruthMap::clearance(double x, double y, double cap) const {
  const double r = resolution_;
  const int k = static_cast<int>(std::ceil(cap / r)) + 1;
  const int cx = static_cast<int>(std::floor((x - origin_x_) / r));
  const int cy = static_cast<int>(std::floor((y - origin_y_) / r));
  double best2 = cap * cap;
  for (int py = std::max(0, cy - k); py <= std::min(height_ - 1, cy + k); ++py) {
    for (int px = std::max(0, cx - k); px <= std::min(width_ - 1, cx + k); ++px) {
      if (at(px, py) != Truth::kOccupied) continue;
      const double x0 = origin_x_ + px * r, y0 = origin_y_ + py * r;
      const double dx = x < x0 ? x0 - x : (x > x0 + r ? x - x0 - r : 0.0);
      const double dy = y < y0 ? y0 - y : (y > y0 + r ? y - y0 - r : 0.0);
      best2 = std::min(best2, dx * dx + dy * dy);
    }
  }
  return std::sqrt(best2);
}

TruthMap::ObstacleAgreement TruthMap::obstacle_agreement(const GridMap& grid) const {
  ObstacleAgreement out;
  const GridGeometry& g = grid.geometry();
  for (int i = 0; i < grid.cell_count(); ++i) {
    if (grid.state(i) != CellState::kOccupied) continue;
    ++out.obstacle_cells;
    const CellCoord c = grid.coord(i);
    // The cell's square grown by one sub-cell, the map's error bound: a
    // return on an obstacle face that lies on a cell edge is kept in the
    // cell the beam came through (GridMap's sub-cells, docs/maps.md).
    const double grow = g.resolution / GridMap::kSubCells;
    const double x0 = g.origin.x() + c.x * g.resolution - grow, y0 = g.origin.y() + c.y * g.resolution - grow;
    const double side = g.resolution + 2 * grow;
    const int px0 = std::max(0, static_cast<int>(std::floor((x0 - origin_x_) / resolution_ + 1e-9)));
    const int py0 = std::max(0, static_cast<int>(std::floor((y0 - origin_y_) / resolution_ + 1e-9)));
    const int px1 = std::min(width_, static_cast<int>(std::ceil((x0 + side - origin_x_) / resolution_ - 1e-9)));
    const int py1 = std::min(height_, static_cast<int>(std::ceil((y0 + side - origin_y_) / resolution_ - 1e-9)));
    bool there = false;
    for (int py = py0; py < py1 && !there; ++py)
      for (int px = px0; px < px1 && !there; ++px) there = at(px, py) == Truth::kOccupied;
    if (!there) ++out.free_in_truth;
  }
  return out;
}

double TruthMap::raycast(double x, double y, double angle, double max_range) const {
  // Amanatides-Woo grid traversal: visits every pixel the ray crosses.
  const double r = resolution_;
  const double dx = std::cos(angle), dy = std::sin(angle);
  double gx = (x - origin_x_) / r, gy = (y - origin_y_) / r;
  int px = static_cast<int>(std::floor(gx)), py = static_cast<int>(std::floor(gy));
  const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
  const double inf = 1e30;
  const double t_delta_x = dx != 0.0 ? r / std::fabs(dx) : inf;
  const double t_delta_y = dy != 0.0 ? r / std::fabs(dy) : inf;
  double t_max_x = dx != 0.0 ? ((dx > 0 ? (px + 1 - gx) : (gx - px)) * r) / std::fabs(dx) : inf;
  double t_max_y = dy != 0.0 ? ((dy > 0 ? (py + 1 - gy) : (gy - py)) * r) / std::fabs(dy) : inf;
  double t = 0.0;
  while (t <= max_range) {
    if (px < 0 || py < 0 || px >= width_ || py >= height_) return std::min(t, max_range);
    if (at(px, py) == Truth::kOccupied) return std::min(t, max_range);
    if (t_max_x < t_max_y) {
      t = t_max_x;
      t_max_x += t_delta_x;
      px += step_x;
    } else {
      t = t_max_y;
      t_max_y += t_delta_y;
      py += step_y;
    }
  }
  return max_range;
}

void check_truth_size(double width, double height, const std::string& origin) {
  if (width >= 1 && height >= 1 && width * height <= static_cast<double>(TruthMap::kMaxPixels)) return;
  char why[256];
  std::snprintf(why, sizeof why, "%s: a map of %.6g x %.6g pixels is over the simulator's limit of %lld pixels (4096 x 4096)",
                origin.c_str(), width, height, TruthMap::kMaxPixels);
  throw host::InputError(why);
}

TruthMap::TruthMap(int width, int height, double resolution, double origin_x, double origin_y)
    : width_(width), height_(height), resolution_(resolution), origin_x_(origin_x), origin_y_(origin_y) {
  check_truth_size(width, height, "map");
  cells_.assign(static_cast<std::size_t>(width) * height, static_cast<std::uint8_t>(Truth::kFree));
}

void TruthMap::configure_grid(double resolution, const SafetyParams& safety, GridMap& grid) const {
  if (!(resolution > 0.0) || !std::isfinite(resolution)) throw host::InputError("--resolution must be a positive number of metres");
  // Cells covering the whole map; the -1e-9 keeps an exact multiple from gaining a cell.
  // Counted in floating point first: a huge map or a tiny cell overflows no integer.
  const double nx = std::max(1.0, std::ceil(size_x() / resolution - 1e-9));
  const double ny = std::max(1.0, std::ceil(size_y() / resolution - 1e-9));
  if (nx * ny > static_cast<double>(kMaxCells)) {
    char why[256];
    std::snprintf(why, sizeof why,
                  "map of %.0f x %.0f cells at %g m exceeds the planner's capacity of %zu cells; use --resolution %.3g or "
                  "coarser",
                  nx, ny, resolution, kMaxCells, resolution * std::sqrt(nx * ny / static_cast<double>(kMaxCells)) * 1.001);
    throw host::InputError(why);
  }
  GridGeometry g;
  g.nx = static_cast<int>(nx);
  g.ny = static_cast<int>(ny);
  g.nz = 1;
  g.resolution = resolution;
  g.origin = Vec3(origin_x_, origin_y_, 0.0);
  const Status st = grid.configure(g, safety);
  if (st != Status::kOk) throw host::InputError(std::string("cannot build the planning grid: ") + to_string(st));
}

void TruthMap::to_grid(double resolution, const SafetyParams& safety, GridMap& grid) const {
  configure_grid(resolution, safety, grid);
  const GridGeometry& g = grid.geometry();
  // Unknown pixels make their cells unknown (pixels straddling a cell edge
  // count in both); then every occupied pixel is added as the obstacle it is,
  // so the planning grid knows where in a cell the obstacle lies.
  grid.fill(CellState::kFree);
  const double eps = 1e-9;
  // A cell index, clamped in floating point before it becomes an int.
  auto cell = [](double v, int n) { return static_cast<int>(std::clamp(v, 0.0, n - 1.0)); };
  for (int py = 0; py < height_; ++py) {
    const int cy0 = cell(std::floor(py * resolution_ / resolution + eps), g.ny);
    const int cy1 = cell(std::ceil((py + 1) * resolution_ / resolution - eps) - 1, g.ny);
    for (int px = 0; px < width_; ++px) {
      if (at(px, py) != Truth::kUnknown) continue;
      const int cx0 = cell(std::floor(px * resolution_ / resolution + eps), g.nx);
      const int cx1 = cell(std::ceil((px + 1) * resolution_ / resolution - eps) - 1, g.nx);
      for (int cy = cy0; cy <= cy1; ++cy)
        for (int cx = cx0; cx <= cx1; ++cx) grid.set_state({cx, cy, 0}, CellState::kUnknown);
    }
  }
  for (int py = 0; py < height_; ++py) {
    const double y = origin_y_ + py * resolution_;
    for (int px = 0; px < width_; ++px) {
      if (at(px, py) != Truth::kOccupied) continue;
      const double x = origin_x_ + px * resolution_;
      grid.add_obstacle_box(x, y, x + resolution_, y + resolution_);
    }
  }
  grid.update_layers();
}

}  // namespace dqp::sim
