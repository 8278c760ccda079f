#include "dqp/grid_map.hpp"

#include <algorithm>
#include <cmath>

namespace dqp {

namespace {

int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

}  // namespace

void GridMap::Box::add(const CellCoord& c) {
  if (!valid) {
    lo = hi = c;
    valid = true;
    return;
  }
  lo = {std::min(lo.x, c.x), std::min(lo.y, c.y), std::min(lo.z, c.z)};
  hi = {std::max(hi.x, c.x), std::max(hi.y, c.y), std::max(hi.z, c.z)};
}

Status GridMap::configure(const GridGeometry& geometry, const SafetyParams& safety) {
  // Written so that NaN and the infinities fail.
  if (geometry.nx <= 0 || geometry.ny <= 0 || geometry.nz <= 0 || !(geometry.resolution > 0.0) ||
      !std::isfinite(geometry.resolution) || !(safety.robot_radius >= 0.0) || !std::isfinite(safety.robot_radius) ||
      !(safety.risk_zone >= 0.0) || !std::isfinite(safety.risk_zone) || !(safety.risk_weight >= 0.0) ||
      !std::isfinite(safety.risk_weight) || !geometry.origin.allFinite() || safety.robot_radius > kMaxSafetyDistance ||
      safety.risk_zone > kMaxSafetyDistance || geometry.resolution > kMaxSafetyDistance ||
      geometry.origin.cwiseAbs().maxCoeff() > kMaxOriginDistance) {
    return Status::kInvalidArgument;
  }
  const long long cells = static_cast<long long>(geometry.nx) * geometry.ny * geometry.nz;
  if (cells > static_cast<long long>(kMaxCells)) return Status::kCapacityExceeded;
  geo_ = geometry;
  safety_ = safety;
  count_ = static_cast<int>(cells);
  fill(CellState::kUnknown);
  return Status::kOk;
}

void GridMap::fill(CellState s) {
  std::fill(state_, state_ + count_, static_cast<std::uint8_t>(s));
  occupied_ = s == CellState::kOccupied ? count_ : 0;
  stale_ = Box{};
  stale_.add({0, 0, 0});
  stale_.add({geo_.nx - 1, geo_.ny - 1, geo_.nz - 1});
}

bool GridMap::contains(const Vec3& p) const {
  CellCoord c;
  return world_to_cell(p, c);
}

bool GridMap::world_to_cell(const Vec3& p, CellCoord& out) const {
  if (!p.allFinite()) return false;
  const Vec3 local = (p - geo_.origin) / geo_.resolution;
  const double fx = std::floor(local.x());
  const double fy = std::floor(local.y());
  const double fz = is_3d() ? std::floor(local.z()) : 0.0;
  if (fx < 0 || fy < 0 || fz < 0 || fx >= geo_.nx || fy >= geo_.ny || fz >= geo_.nz) return false;
  out = {static_cast<int>(fx), static_cast<int>(fy), static_cast<int>(fz)};
  return true;
}

Vec3 GridMap::cell_center(const CellCoord& c) const {
  const double r = geo_.resolution;
  return {geo_.origin.x() + (c.x + 0.5) * r, geo_.origin.y() + (c.y + 0.5) * r,
          is_3d() ? geo_.origin.z() + (c.z + 0.5) * r : geo_.origin.z()};
}

void GridMap::set_state(const CellCoord& c, CellState s) {
  if (!in_bounds(c)) return;
  std::uint8_t& cell = state_[index(c)];
  const auto v = static_cast<std::uint8_t>(s);
  if (cell == v) return;
  const bool was_occupied = cell == static_cast<std::uint8_t>(CellState::kOccupied);
  const bool now_occupied = s == CellState::kOccupied;
  cell = v;
  if (was_occupied != now_occupied) {
    occupied_ += now_occupied ? 1 : -1;
    stale_.add(c);
  }
}

double GridMap::clearance_cap() const {
  return std::max(safety_.robot_radius, safety_.risk_zone) + geo_.resolution;
}

int GridMap::window_cells() const {
  // No obstacle is farther away than the grid is long: a safety distance of
  // any size searches at most the whole grid (and overflows no int).
  const double extent = std::max({geo_.nx, geo_.ny, geo_.nz});
  return static_cast<int>(std::min(std::ceil(clearance_cap() / geo_.resolution), extent));
}

// Squared distance from p to the cube of `cell` (a column of infinite height in 2D).
double GridMap::box_sqdist(const CellCoord& cell, const Vec3& p) const {
  const double r = geo_.resolution;
  auto axis = [r](double v, double lo) {
    const double hi = lo + r;
    return v < lo ? lo - v : (v > hi ? v - hi : 0.0);
  };
  const double dx = axis(p.x(), geo_.origin.x() + cell.x * r);
  const double dy = axis(p.y(), geo_.origin.y() + cell.y * r);
  const double dz = is_3d() ? axis(p.z(), geo_.origin.z() + cell.z * r) : 0.0;
  return dx * dx + dy * dy + dz * dz;
}

void GridMap::update_layers() {
  if (!stale_.valid) return;
  const int k = window_cells();
  const int kz = is_3d() ? k : 0;
  const double cap = clearance_cap();
  // Cells whose clearance can change: the stale box grown by the search window.
  const CellCoord lo{clampi(stale_.lo.x - k, 0, geo_.nx - 1), clampi(stale_.lo.y - k, 0, geo_.ny - 1),
                     clampi(stale_.lo.z - kz, 0, geo_.nz - 1)};
  const CellCoord hi{clampi(stale_.hi.x + k, 0, geo_.nx - 1), clampi(stale_.hi.y + k, 0, geo_.ny - 1),
                     clampi(stale_.hi.z + kz, 0, geo_.nz - 1)};
  if (is_3d()) {
    for (int z = lo.z; z <= hi.z; ++z)
      for (int y = lo.y; y <= hi.y; ++y)
        for (int x = lo.x; x <= hi.x; ++x) {
          const CellCoord c{x, y, z};
          const int i = index(c);
          set_layers(i, state(i) == CellState::kOccupied ? 0.0 : nearest_occupied_sqdist(cell_center(c), c, k, cap * cap));
        }
  } else {
    update_layers_2d(lo, hi, k, cap);
  }
  stale_ = Box{};
}

void GridMap::set_layers(int i, double sqdist) {
  const double d = std::min(std::sqrt(sqdist), clearance_cap());
  clearance_[i] = static_cast<float>(d);
  std::uint8_t f = 0;
  if (d < safety_.robot_radius) f |= kForbidden;
  else if (d < safety_.risk_zone) f |= kRisky;
  flags_[i] = f;
}

// The squared distance from a cell centre to a cell's square splits into an
// x and a y part, each growing with the cell offset along its axis. So the
// nearest occupied cell of each row is the nearest one on its left or right
// (pass 1, one sweep each way per row, kept in nearest_x_), and a cell's
// clearance is the least over the rows within the window of that row's part
// plus the y part (pass 2): O(cells * k) instead of O(cells * k^2), and
// exactly the values of the search over the whole window (the same formula,
// box_sqdist, on the same candidates).
void GridMap::update_layers_2d(const CellCoord& lo, const CellCoord& hi, int k, double cap) {
  const int y0 = std::max(0, lo.y - k), y1 = std::min(geo_.ny - 1, hi.y + k);
  const int x0 = std::max(0, lo.x - k), x1 = std::min(geo_.nx - 1, hi.x + k);
  for (int y = y0; y <= y1; ++y) {
    const int row = geo_.nx * y;
    int last = -1;  // the nearest occupied cell so far on the left, in this row
    for (int x = x0; x <= hi.x; ++x) {
      if (state(row + x) == CellState::kOccupied) last = x;
      if (x >= lo.x) nearest_x_[row + x] = last >= 0 && x - last <= k ? last : -1;
    }
    last = -1;  // now on the right: the nearer of the two wins
    for (int x = x1; x >= lo.x; --x) {
      if (state(row + x) == CellState::kOccupied) last = x;
      if (x > hi.x || last < 0 || last - x > k) continue;
      const int left = nearest_x_[row + x];
      if (left < 0 || last - x < x - left) nearest_x_[row + x] = last;
    }
  }
  const double cap2 = cap * cap;
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      const CellCoord c{x, y, 0};
      const int i = index(c);
      if (state(i) == CellState::kOccupied) {
        set_layers(i, 0.0);
        continue;
      }
      const Vec3 p = cell_center(c);
      double best = cap2;
      for (int yy = std::max(0, y - k); yy <= std::min(geo_.ny - 1, y + k); ++yy) {
        const int nx = nearest_x_[geo_.nx * yy + x];
        if (nx >= 0) best = std::min(best, box_sqdist({nx, yy, 0}, p));
      }
      set_layers(i, best);
    }
  }
}

double GridMap::nearest_occupied_sqdist(const Vec3& p, const CellCoord& around, int k, double cap2) const {
  const int kz = is_3d() ? k : 0;
  double best = cap2;
  for (int z = std::max(0, around.z - kz); z <= std::min(geo_.nz - 1, around.z + kz); ++z) {
    for (int y = std::max(0, around.y - k); y <= std::min(geo_.ny - 1, around.y + k); ++y) {
      for (int x = std::max(0, around.x - k); x <= std::min(geo_.nx - 1, around.x + k); ++x) {
        const CellCoord c{x, y, z};
        if (state(index(c)) != CellState::kOccupied) continue;
        best = std::min(best, box_sqdist(c, p));
      }
    }
  }
  return best;
}

double GridMap::point_clearance(const Vec3& p, double cap) const {
  if (!p.allFinite() || !(cap >= 0.0)) return 0.0;
  // Cell coordinates clamped in floating point, one cell beyond the grid at
  // most: a point far outside finds what a point at the edge finds, or less.
  const Vec3 local = (p - geo_.origin) / geo_.resolution;
  auto axis = [](double v, int n) { return static_cast<int>(std::clamp(std::floor(v), -1.0, static_cast<double>(n))); };
  const CellCoord around{axis(local.x(), geo_.nx), axis(local.y(), geo_.ny), is_3d() ? axis(local.z(), geo_.nz) : 0};
  const double extent = std::max({geo_.nx, geo_.ny, geo_.nz}) + 1.0;
  const int k = static_cast<int>(std::min(std::ceil(cap / geo_.resolution), extent)) + 1;
  return std::sqrt(nearest_occupied_sqdist(p, around, k, cap * cap));
}

bool GridMap::segment_clear(const Vec3& a, const Vec3& b, double radius) const {
  if (!contains(a) || !contains(b)) return false;  // the map is a box: inside at both ends is inside throughout
  const double r = geo_.resolution;
  const double r2 = radius * radius;
  const Vec3 d = b - a;
  // Pieces of at most two cells keep each piece's search box small.
  const int pieces = std::max(1, static_cast<int>(std::ceil(d.norm() / (2.0 * r))));
  for (int piece = 0; piece < pieces; ++piece) {
    const double t0 = static_cast<double>(piece) / pieces;
    const double t1 = static_cast<double>(piece + 1) / pieces;
    const Vec3 pa = a + d * t0;
    const Vec3 pb = a + d * t1;
    const Vec3 lo = (pa.cwiseMin(pb) - geo_.origin).array() - radius;
    const Vec3 hi = (pa.cwiseMax(pb) - geo_.origin).array() + radius;
    // Clamped in floating point: a radius of any size overflows no int.
    auto cell = [r](double v, int n) { return static_cast<int>(std::clamp(std::floor(v / r), 0.0, n - 1.0)); };
    const int x0 = cell(lo.x(), geo_.nx), x1 = cell(hi.x(), geo_.nx);
    const int y0 = cell(lo.y(), geo_.ny), y1 = cell(hi.y(), geo_.ny);
    const int z0 = is_3d() ? cell(lo.z(), geo_.nz) : 0, z1 = is_3d() ? cell(hi.z(), geo_.nz) : 0;
    for (int z = z0; z <= z1; ++z) {
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const CellCoord c{x, y, z};
          if (state(index(c)) != CellState::kOccupied) continue;
          // Squared distance to a box is convex along a line: a ternary search
          // on the piece finds its minimum.
          double lo_t = t0;
          double hi_t = t1;
          for (int it = 0; it < 48; ++it) {
            const double m1 = lo_t + (hi_t - lo_t) / 3.0;
            const double m2 = hi_t - (hi_t - lo_t) / 3.0;
            if (box_sqdist(c, a + d * m1) < box_sqdist(c, a + d * m2)) hi_t = m2;
            else lo_t = m1;
          }
          if (box_sqdist(c, a + d * (0.5 * (lo_t + hi_t))) < r2) return false;
        }
      }
    }
  }
  return true;
}

double GridMap::clearance_at(const Vec3& p) const {
  const double r = geo_.resolution;
  const Vec3 local = (p - geo_.origin) / r - Vec3::Constant(0.5);
  auto split = [](double v, int n, int& i0, double& f) {
    const double fl = std::floor(v);
    i0 = clampi(static_cast<int>(fl), 0, n - 1);
    f = std::clamp(v - fl, 0.0, 1.0);
    if (i0 == n - 1) f = 0.0;
  };
  int x0, y0, z0 = 0;
  double fx, fy, fz = 0.0;
  split(local.x(), geo_.nx, x0, fx);
  split(local.y(), geo_.ny, y0, fy);
  if (is_3d()) split(local.z(), geo_.nz, z0, fz);
  const int x1 = std::min(x0 + 1, geo_.nx - 1);
  const int y1 = std::min(y0 + 1, geo_.ny - 1);
  const int z1 = std::min(z0 + 1, geo_.nz - 1);
  auto at = [&](int x, int y, int z) { return static_cast<double>(clearance_[index({x, y, z})]); };
  auto plane = [&](int z) {
    const double a = at(x0, y0, z) * (1 - fx) + at(x1, y0, z) * fx;
    const double b = at(x0, y1, z) * (1 - fx) + at(x1, y1, z) * fx;
    return a * (1 - fy) + b * fy;
  };
  return plane(z0) * (1 - fz) + plane(z1) * fz;
}

double GridMap::segment_risk_length(const Vec3& a, const Vec3& b) const {
  const double len = (b - a).norm();
  if (!(len > 0.0) || !std::isfinite(len)) return 0.0;
  // Quarter-cell samples; a segment longer than the grid is sampled no finer
  // than one across the grid (the bound also keeps the count an int).
  const double most = 4.0 * (geo_.nx + geo_.ny + geo_.nz);
  const int steps = static_cast<int>(std::clamp(std::ceil(len / (0.25 * geo_.resolution)), 1.0, most));
  const double step_len = len / steps;
  double risk = 0.0;
  for (int i = 0; i < steps; ++i) {
    const Vec3 mid = a + (b - a) * ((i + 0.5) / steps);
    if (clearance_at(mid) < safety_.risk_zone) risk += step_len;
  }
  return risk;
}

void reverse(Polyline& p) {
  for (std::size_t i = 0, j = p.size(); i + 1 < j; ++i, --j) {
    const Vec3 t = p[i];
    p[i] = p[j - 1];
    p[j - 1] = t;
  }
}

double polyline_length(const Polyline& p) {
  double len = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) len += (p[i] - p[i - 1]).norm();
  return len;
}

}  // namespace dqp
