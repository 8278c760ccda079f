#include <dqp/map/grid_map.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace dqp {

namespace {

constexpr int kSub = GridMap::kSubCells;
constexpr GridMap::SubRow kFullRow = 0xFFFF;

int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

// floor(v) as an int, clamped to [lo, hi] in floating point first: a value of
// any size (or NaN, which goes to lo) overflows no int. Compared before it is
// rounded (floor(v) >= lo exactly when v >= lo, floor(v) > hi exactly when
// v >= hi + 1), then truncated: cheaper than std::floor's general path.
int floor_index(double v, int lo, int hi) {
  if (!(v >= lo)) return lo;
  if (v >= hi + 1.0) return hi;
  const int truncated = static_cast<int>(v);
  return v < truncated ? truncated - 1 : truncated;
}

// std::ceil(v) for 0 <= v <= INT_MAX, by truncation: cheaper than its general path.
int ceil_count(double v) {
  const int truncated = static_cast<int>(v);
  return truncated < v ? truncated + 1 : truncated;
}

int highest_bit(unsigned bits) { return std::bit_width(bits) - 1; }
int lowest_bit(unsigned bits) { return std::countr_zero(bits); }

bool is_full(const GridMap::SubMask& m) {
  return std::all_of(m.rows, m.rows + kSub, [](GridMap::SubRow r) { return r == kFullRow; });
}

// Distance from u to the interval [lo, hi] along one axis.
double gap(double u, double lo, double hi) { return u < lo ? lo - u : (u > hi ? u - hi : 0.0); }

// Distance, in sub-cells, from u (sub-cells from the cell's low x edge) to the
// nearest set sub-cell of one mask row (bits != 0).
double row_gap(unsigned bits, double u) {
  if (u <= 0.0) return lowest_bit(bits) - u;
  if (u >= kSub) return u - (highest_bit(bits) + 1);
  const int at = std::min(static_cast<int>(u), kSub - 1);
  if ((bits >> at) & 1U) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  const unsigned left = bits & ((1U << at) - 1U);
  const unsigned right = bits & ~((2U << at) - 1U);
  if (left) best = u - (highest_bit(left) + 1);
  if (right) best = std::min(best, lowest_bit(right) - u);
  return best;
}

// One axis of the interpolation between cell centres: the cells either side
// of v (in cells, 0 at the first cell's centre, clamped to the grid) and the
// weight of the upper one.
struct Lerp {
  int lo;
  int hi;
  double f;
};
inline Lerp lerp_axis(double v, int n) {
  Lerp s;
  if (v >= 0.0 && v < n - 1) {  // between two centres, as most are: the floor is the truncation
    s.lo = static_cast<int>(v);
    s.f = v - s.lo;
    s.hi = s.lo + 1;
    return s;
  }
  // std::floor(v), cheaper than std::floor's general path (a sixth of a
  // plan's pruning): below 2^52 by truncation, above it v is whole already.
  const double truncated = std::fabs(v) < 0x1p52 ? static_cast<double>(static_cast<long long>(v)) : v;
  const double fl = truncated > v ? truncated - 1.0 : truncated;
  s.lo = !(fl >= 0.0) ? 0 : (fl > n - 1 ? n - 1 : static_cast<int>(fl));  // clamped as a double: no int overflow
  s.f = s.lo == n - 1 ? 0.0 : std::clamp(v - fl, 0.0, 1.0);
  s.hi = std::min(s.lo + 1, n - 1);
  return s;
}

// Bilinear blend of one plane of per-cell values (row length nx).
inline double blend_plane(const float* plane, int nx, const Lerp& x, const Lerp& y) {
  auto at = [&](int i, int j) { return static_cast<double>(plane[i + nx * j]); };
  const double low = at(x.lo, y.lo) * (1 - x.f) + at(x.hi, y.lo) * x.f;
  const double high = at(x.lo, y.hi) * (1 - x.f) + at(x.hi, y.hi) * x.f;
  return low * (1 - y.f) + high * y.f;
}

struct Box3 {
  Vec3 lo;
  Vec3 hi;
};

// Squared distance from p to box b; `with_z` false: b is a column of infinite height.
double point_box_sqdist(const Vec3& p, const Box3& b, bool with_z) {
  const double dx = gap(p.x(), b.lo.x(), b.hi.x());
  const double dy = gap(p.y(), b.lo.y(), b.hi.y());
  const double dz = with_z ? gap(p.z(), b.lo.z(), b.hi.z()) : 0.0;
  return dx * dx + dy * dy + dz * dz;
}

double point_segment_sqdist_2d(double px, double py, const Vec3& a, const Vec3& b) {
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0.0 ? ((px - a.x()) * dx + (py - a.y()) * dy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double ex = a.x() + t * dx - px, ey = a.y() + t * dy - py;
  return ex * ex + ey * ey;
}

// Whether segment a-b meets the rectangle (Liang-Barsky clipping in x-y).
bool segment_meets_rect(const Vec3& a, const Vec3& b, const Box3& r) {
  double t0 = 0.0, t1 = 1.0;
  const double d[2] = {b.x() - a.x(), b.y() - a.y()};
  const double o[2] = {a.x(), a.y()};
  const double lo[2] = {r.lo.x(), r.lo.y()};
  const double hi[2] = {r.hi.x(), r.hi.y()};
  for (int axis = 0; axis < 2; ++axis) {
    if (d[axis] == 0.0) {
      if (o[axis] < lo[axis] || o[axis] > hi[axis]) return false;
      continue;
    }
    double ta = (lo[axis] - o[axis]) / d[axis], tb = (hi[axis] - o[axis]) / d[axis];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Squared distance from segment a-b to box b. In x-y (a 2D map) exact: zero
// when they meet, else the least of the ends to the rectangle and the
// corners to the segment (two disjoint convex shapes are nearest at a vertex
// of one). With z, by ternary search: the distance is convex along the line.
double segment_box_sqdist(const Vec3& a, const Vec3& b, const Box3& box, bool with_z) {
  if (!with_z) {
    if (segment_meets_rect(a, b, box)) return 0.0;
    double best = std::min(point_box_sqdist(a, box, false), point_box_sqdist(b, box, false));
    for (const double cx : {box.lo.x(), box.hi.x()})
      for (const double cy : {box.lo.y(), box.hi.y()}) best = std::min(best, point_segment_sqdist_2d(cx, cy, a, b));
    return best;
  }
  const Vec3 d = b - a;
  double lo_t = 0.0, hi_t = 1.0;
  for (int it = 0; it < 48; ++it) {
    const double m1 = lo_t + (hi_t - lo_t) / 3.0;
    const double m2 = hi_t - (hi_t - lo_t) / 3.0;
    if (point_box_sqdist(a + d * m1, box, true) < point_box_sqdist(a + d * m2, box, true)) hi_t = m2;
    else lo_t = m1;
  }
  return point_box_sqdist(a + d * (0.5 * (lo_t + hi_t)), box, true);
}

// The planners' moves in the order of their bits (GridMap::move_bit).
constexpr int kMoveOffsets[10][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},   {0, -1, 0}, {1, 1, 0},
                                     {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0}, {0, 0, 1},  {0, 0, -1}};

constexpr bool offsets_match_bits() {
  for (int b = 0; b < 10; ++b)
    if (GridMap::move_bit(kMoveOffsets[b][0], kMoveOffsets[b][1], kMoveOffsets[b][2]) != b) return false;
  return true;
}
static_assert(offsets_match_bits(), "kMoveOffsets must follow GridMap::move_bit");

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

GridMap& GridMap::operator=(const GridMap& other) {
  if (this == &other) return *this;
  geo_ = other.geo_;
  safety_ = other.safety_;
  count_ = other.count_;
  occupied_ = other.occupied_;
  stale_ = other.stale_;
  changed_count_ = other.changed_count_;
  std::copy(other.changed_, other.changed_ + std::min(changed_count_, kMaxChangedCells), changed_);
  const int n = count_;
  std::copy(other.state_, other.state_ + n, state_);
  std::copy(other.flags_, other.flags_ + n, flags_);
  std::copy(other.moves_, other.moves_ + n, moves_);
  std::copy(other.clearance_, other.clearance_ + n, clearance_);
  std::copy(other.mask_, other.mask_ + n, mask_);
  std::copy(other.evidence_, other.evidence_ + n, evidence_);
  return *this;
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
  safety_.robot_radius = std::max(safety.robot_radius, kMinRobotRadius);
  count_ = static_cast<int>(cells);
  fill(CellState::kUnknown);
  return Status::kOk;
}

Status GridMap::set_robot_radius(double radius) {
  if (!(radius >= 0.0) || radius > kMaxSafetyDistance) return Status::kInvalidArgument;
  safety_.robot_radius = std::max(radius, kMinRobotRadius);
  mark_all_stale();
  return Status::kOk;
}

namespace {

std::int8_t evidence_of(CellState s) {
  return s == CellState::kOccupied ? GridMap::kEvidence.max : s == CellState::kFree ? GridMap::kEvidence.min : 0;
}

}  // namespace

void GridMap::fill(CellState s) {
  std::fill(state_, state_ + count_, static_cast<std::uint8_t>(s));
  std::fill(evidence_, evidence_ + count_, evidence_of(s));
  std::fill(observed_, observed_ + count_, std::uint8_t{0});
  scan_number_ = 0;
  SubMask m{};
  if (s == CellState::kOccupied) std::fill(m.rows, m.rows + kSub, kFullRow);
  std::fill(mask_, mask_ + count_, m);
  occupied_ = s == CellState::kOccupied ? count_ : 0;
  mark_all_stale();
}

bool GridMap::contains(const Vec3& p) const {
  CellCoord c;
  return world_to_cell(p, c);
}

bool GridMap::world_to_cell(const Vec3& p, CellCoord& out) const {
  if (!p.allFinite()) return false;
  const Vec3 local = (p - geo_.origin) / geo_.resolution;
  // A coordinate's floor is in [0, n) exactly when it is: then truncating is flooring.
  auto inside = [](double v, int n) { return v >= 0.0 && v < n; };
  if (!inside(local.x(), geo_.nx) || !inside(local.y(), geo_.ny) || (is_3d() && !inside(local.z(), geo_.nz)))
    return false;
  out = {static_cast<int>(local.x()), static_cast<int>(local.y()), is_3d() ? static_cast<int>(local.z()) : 0};
  return true;
}

Vec3 GridMap::cell_center(const CellCoord& c) const {
  const double r = geo_.resolution;
  return {geo_.origin.x() + (c.x + 0.5) * r, geo_.origin.y() + (c.y + 0.5) * r,
          is_3d() ? geo_.origin.z() + (c.z + 0.5) * r : geo_.origin.z()};
}

void GridMap::mark_stale(const CellCoord& c, bool grew) {
  stale_.add(c);
  if (changed_count_ > kMaxChangedCells) return;
  if (changed_count_ > 0) {  // a cell's run of sub-cells, one beam after another: one entry
    const ChangedCell& last = changed_[changed_count_ - 1];
    if (last.cell == c && last.grew == grew) return;
  }
  if (changed_count_ < kMaxChangedCells) changed_[changed_count_] = {c, grew};
  ++changed_count_;
}

void GridMap::mark_all_stale() {
  stale_ = Box{};
  stale_.add({0, 0, 0});
  stale_.add({geo_.nx - 1, geo_.ny - 1, geo_.nz - 1});
  changed_count_ = kMaxChangedCells + 1;
}

void GridMap::set_state(const CellCoord& c, CellState s) {
  if (!in_bounds(c)) return;
  const int i = index(c);
  const bool was_occupied = state_[i] == static_cast<std::uint8_t>(CellState::kOccupied);
  if (s == CellState::kOccupied) {
    if (!is_full(mask_[i])) {
      std::fill(mask_[i].rows, mask_[i].rows + kSub, kFullRow);
      mark_stale(c, true);
    }
    if (!was_occupied) ++occupied_;
  } else if (was_occupied) {
    mask_[i] = SubMask{};
    --occupied_;
    mark_stale(c, false);
  }
  state_[i] = static_cast<std::uint8_t>(s);
  evidence_[i] = evidence_of(s);
}

GridMap::Added GridMap::add_obstacle_point(const Vec3& p) {
  CellCoord c;
  if (!world_to_cell(p, c)) return Added::kNothing;
  evidence_[index(c)] = kEvidence.max;
  return mark_point(c, p);
}

GridMap::Added GridMap::mark_point(const CellCoord& c, const Vec3& p) {
  const int i = index(c);
  const double s = geo_.resolution / kSub;
  const int u = floor_index((p.x() - (geo_.origin.x() + c.x * geo_.resolution)) / s, 0, kSub - 1);
  const int v = floor_index((p.y() - (geo_.origin.y() + c.y * geo_.resolution)) / s, 0, kSub - 1);
  const auto bit = static_cast<SubRow>(1U << u);
  const bool was_occupied = state_[i] == static_cast<std::uint8_t>(CellState::kOccupied);
  if (was_occupied && (mask_[i].rows[v] & bit)) return Added::kNothing;
  mask_[i].rows[v] = static_cast<SubRow>(mask_[i].rows[v] | bit);
  mark_stale(c, true);
  if (was_occupied) return Added::kSubCell;
  state_[i] = static_cast<std::uint8_t>(CellState::kOccupied);
  ++occupied_;
  return Added::kCell;
}

void GridMap::begin_scan() {
  if (++scan_number_ > 127) {  // the marks wrap: forget them all
    std::fill(observed_, observed_ + count_, std::uint8_t{0});
    scan_number_ = 1;
  }
}

GridMap::Added GridMap::observe_return(const Vec3& p) {
  CellCoord c;
  if (!world_to_cell(p, c)) return Added::kNothing;
  const int i = index(c);
  const auto hit_mark = static_cast<std::uint8_t>(2 * scan_number_ + 1);
  if (observed_[i] != hit_mark) {
    observed_[i] = hit_mark;
    const int raised = std::max<int>(evidence_[i], 0) + kEvidence.hit;
    evidence_[i] = static_cast<std::int8_t>(std::min<int>(raised, kEvidence.max));
  }
  return mark_point(c, p);
}

bool GridMap::crosses_mask(const CellCoord& c, const Vec3& a, const Vec3& b) const {
  // A walk through the 16 x 16 sub-cells (Amanatides-Woo at sub-cell scale).
  const SubMask& m = mask_[index(c)];
  const double s = geo_.resolution / kSub;
  const double x0 = geo_.origin.x() + c.x * geo_.resolution, y0 = geo_.origin.y() + c.y * geo_.resolution;
  const double ua = (a.x() - x0) / s, va = (a.y() - y0) / s, ub = (b.x() - x0) / s, vb = (b.y() - y0) / s;
  int u = floor_index(ua, 0, kSub - 1), v = floor_index(va, 0, kSub - 1);
  const int u_end = floor_index(ub, 0, kSub - 1), v_end = floor_index(vb, 0, kSub - 1);
  const double du = ub - ua, dv = vb - va;
  const int su = du > 0 ? 1 : -1, sv = dv > 0 ? 1 : -1;
  const double inf = 1e300;
  double next_u = du != 0 ? ((du > 0 ? u + 1 - ua : ua - u)) / std::fabs(du) : inf;
  double next_v = dv != 0 ? ((dv > 0 ? v + 1 - va : va - v)) / std::fabs(dv) : inf;
  const double step_u = du != 0 ? 1.0 / std::fabs(du) : inf, step_v = dv != 0 ? 1.0 / std::fabs(dv) : inf;
  for (int n = 0; n <= 2 * kSub; ++n) {
    if ((m.rows[v] >> u) & 1U) return true;
    if (u == u_end && v == v_end) return false;
    if (next_u < next_v) {
      next_u += step_u;
      u = std::clamp(u + su, 0, kSub - 1);
    } else {
      next_v += step_v;
      v = std::clamp(v + sv, 0, kSub - 1);
    }
  }
  return false;
}

GridMap::Passed GridMap::observe_pass(const CellCoord& c, const Vec3& in, const Vec3& out) {
  const int i = index(c);
  const auto pass_mark = static_cast<std::uint8_t>(2 * scan_number_);
  if ((observed_[i] | 1) == pass_mark + 1) return Passed::kNothing;  // this scan saw it already
  const bool occupied = state_[i] == static_cast<std::uint8_t>(CellState::kOccupied);
  if (occupied && !crosses_mask(c, in, out)) return Passed::kNothing;  // beside the obstacle, not through it
  observed_[i] = pass_mark;
  evidence_[i] = static_cast<std::int8_t>(std::max<int>(evidence_[i] - kEvidence.miss, kEvidence.min));
  const auto state = static_cast<CellState>(state_[i]);
  if (state == CellState::kFree || (state == CellState::kOccupied && evidence_[i] > 0)) return Passed::kNothing;
  const std::int8_t kept = evidence_[i];
  set_state(c, CellState::kFree);
  evidence_[i] = kept;
  return state == CellState::kUnknown ? Passed::kSeenFree : Passed::kFreed;
}

void GridMap::add_obstacle_box(double x0, double y0, double x1, double y1) {
  const double s = geo_.resolution / kSub;
  // In sub-cells of the whole grid; the box's interior only (an edge within
  // a millionth of a sub-cell of a sub-cell edge is on it).
  const double eps = 1e-6;
  const double u0 = (x0 - geo_.origin.x()) / s, u1 = (x1 - geo_.origin.x()) / s;
  const double v0 = (y0 - geo_.origin.y()) / s, v1 = (y1 - geo_.origin.y()) / s;
  const int sub_nx = geo_.nx * kSub, sub_ny = geo_.ny * kSub;
  if (!(u1 - u0 > 2 * eps) || !(v1 - v0 > 2 * eps) || !(u1 > 0.0) || !(v1 > 0.0) || !(u0 < sub_nx) || !(v0 < sub_ny))
    return;  // empty, NaN, or outside the map
  const int a = floor_index(u0 + eps, 0, sub_nx - 1), b = floor_index(std::ceil(u1 - eps) - 1.0, 0, sub_nx - 1);
  const int c = floor_index(v0 + eps, 0, sub_ny - 1), d = floor_index(std::ceil(v1 - eps) - 1.0, 0, sub_ny - 1);
  for (int z = 0; z < geo_.nz; ++z) {
    for (int cy = c / kSub; cy <= d / kSub; ++cy) {
      for (int cx = a / kSub; cx <= b / kSub; ++cx) {
        const int lo_bit = std::max(a - cx * kSub, 0), hi_bit = std::min(b - cx * kSub, kSub - 1);
        const auto bits = static_cast<SubRow>(((2U << hi_bit) - 1U) & ~((1U << lo_bit) - 1U));
        const int i = index({cx, cy, z});
        for (int j = std::max(c - cy * kSub, 0); j <= std::min(d - cy * kSub, kSub - 1); ++j)
          mask_[i].rows[j] = static_cast<SubRow>(mask_[i].rows[j] | bits);
        if (state_[i] != static_cast<std::uint8_t>(CellState::kOccupied)) {
          state_[i] = static_cast<std::uint8_t>(CellState::kOccupied);
          ++occupied_;
        }
        mark_stale({cx, cy, z}, true);
      }
    }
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
  const double dx = gap(p.x(), geo_.origin.x() + cell.x * r, geo_.origin.x() + (cell.x + 1) * r);
  const double dy = gap(p.y(), geo_.origin.y() + cell.y * r, geo_.origin.y() + (cell.y + 1) * r);
  const double dz = is_3d() ? gap(p.z(), geo_.origin.z() + cell.z * r, geo_.origin.z() + (cell.z + 1) * r) : 0.0;
  return dx * dx + dy * dy + dz * dz;
}

double GridMap::cell_sqdist(const CellCoord& cell, const Vec3& p, double best) const {
  const double box = box_sqdist(cell, p);
  if (box >= best) return best;
  const SubMask& m = mask_[index(cell)];
  if (is_full(m)) return box;
  const double r = geo_.resolution, s = r / kSub, s2 = s * s;
  const double u = (p.x() - (geo_.origin.x() + cell.x * r)) / s;
  const double v = (p.y() - (geo_.origin.y() + cell.y * r)) / s;
  const double dz = is_3d() ? gap(p.z(), geo_.origin.z() + cell.z * r, geo_.origin.z() + (cell.z + 1) * r) : 0.0;
  for (int j = 0; j < kSub; ++j) {
    if (!m.rows[j]) continue;
    const double dy = gap(v, j, j + 1.0);
    const double base = dy * dy * s2 + dz * dz;
    if (base >= best) continue;
    const double dx = row_gap(m.rows[j], u);
    best = std::min(best, base + dx * dx * s2);
  }
  return best;
}

void GridMap::update_layers() {
  if (!stale_.valid) return;
  // Cell by cell, the layers come out bit for bit as the box's do (each
  // cell's clearance and moves are a function of the obstacles near it).
  if (is_3d() || changed_count_ > kMaxChangedCells) update_stale_box();
  else update_changed_cells();
  stale_ = Box{};
  changed_count_ = 0;
}

void GridMap::update_stale_box() {
  const int k = window_cells();
  const int kz = is_3d() ? k : 0;
  const double cap = clearance_cap();
  // Cells whose clearance can change: the stale box grown by the search window.
  const CellCoord lo{clampi(stale_.lo.x - k, 0, geo_.nx - 1), clampi(stale_.lo.y - k, 0, geo_.ny - 1),
                     clampi(stale_.lo.z - kz, 0, geo_.nz - 1)};
  const CellCoord hi{clampi(stale_.hi.x + k, 0, geo_.nx - 1), clampi(stale_.hi.y + k, 0, geo_.ny - 1),
                     clampi(stale_.hi.z + kz, 0, geo_.nz - 1)};
  update_layers_in(lo, hi, k, cap);
  // A move's clearance changes where one of its ends' clearance can: one cell further out.
  update_moves({clampi(lo.x - 1, 0, geo_.nx - 1), clampi(lo.y - 1, 0, geo_.ny - 1), clampi(lo.z - 1, 0, geo_.nz - 1)},
               {clampi(hi.x + 1, 0, geo_.nx - 1), clampi(hi.y + 1, 0, geo_.ny - 1), clampi(hi.z + 1, 0, geo_.nz - 1)});
}

// A scan changes a few dozen cells along the walls it sees, but their box
// spans the whole view: only the cells within reach of a change are redone.
void GridMap::update_changed_cells() {
  const int k = window_cells();
  const double cap = clearance_cap();
  for (int n = 0; n < changed_count_; ++n) {
    const CellCoord& at = changed_[n].cell;
    if (changed_[n].grew) {
      lower_clearance_near(at, k, cap);
    } else {
      update_layers_in({clampi(at.x - k, 0, geo_.nx - 1), clampi(at.y - k, 0, geo_.ny - 1), 0},
                       {clampi(at.x + k, 0, geo_.nx - 1), clampi(at.y + k, 0, geo_.ny - 1), 0}, k, cap);
    }
  }
  update_moves_near_changes(k + 1);  // as the box's: one cell beyond the clearance's reach
}

// The same integer distances as update_layers_in's: a cell centre sits on a
// sub-cell corner, so each axis's part is a whole number of sub-cells.
void GridMap::lower_clearance_near(const CellCoord& at, int k, double cap) {
  const SubMask& m = mask_[index(at)];
  const double s = geo_.resolution / kSub;
  for (int y = std::max(0, at.y - k); y <= std::min(geo_.ny - 1, at.y + k); ++y) {
    const int centre_y = y * kSub + kSub / 2;
    for (int x = std::max(0, at.x - k); x <= std::min(geo_.nx - 1, at.x + k); ++x) {
      const int centre_x = x * kSub + kSub / 2;
      std::int64_t best = std::numeric_limits<std::int64_t>::max();
      for (int j = 0; j < kSub; ++j) {
        const unsigned bits = m.rows[j];
        if (!bits) continue;
        const int sub_row = at.y * kSub + j;
        const std::int64_t dy = sub_row < centre_y ? centre_y - (sub_row + 1) : sub_row - centre_y;
        // The set sub-column nearest the centre: the cell's last one left of
        // it, its first one right of it, or either side within the cell.
        const int base = at.x * kSub;
        const unsigned left = x > at.x ? bits : (x == at.x ? bits & 0x00FFU : 0U);
        const unsigned right = x < at.x ? bits : (x == at.x ? bits & 0xFF00U : 0U);
        std::int64_t dx = std::numeric_limits<std::int32_t>::max();
        if (left) dx = centre_x - (base + highest_bit(left) + 1);
        if (right) dx = std::min<std::int64_t>(dx, base + lowest_bit(right) - centre_x);
        best = std::min(best, dx * dx + dy * dy);
      }
      if (best == std::numeric_limits<std::int64_t>::max()) return;  // no obstacle left in the cell
      const double distance = std::min(std::sqrt(static_cast<double>(best)) * s, cap);
      const int i = geo_.nx * y + x;
      if (static_cast<float>(distance) < clearance_[i]) set_layers(i, distance);
    }
  }
}

// Row by row, the changed cells' reaches merged into runs (the cells in x
// order), so no cell's moves are worked out twice.
void GridMap::update_moves_near_changes(int reach) {
  // A heap sort: std::sort recurses, which the flight loop's stack budget refuses.
  const auto by_x = [](const ChangedCell& a, const ChangedCell& b) { return a.cell.x < b.cell.x; };
  std::make_heap(changed_, changed_ + changed_count_, by_x);
  std::sort_heap(changed_, changed_ + changed_count_, by_x);
  int y_lo = geo_.ny, y_hi = -1;
  for (int n = 0; n < changed_count_; ++n) {
    y_lo = std::min(y_lo, changed_[n].cell.y);
    y_hi = std::max(y_hi, changed_[n].cell.y);
  }
  for (int y = std::max(0, y_lo - reach); y <= std::min(geo_.ny - 1, y_hi + reach); ++y) {
    int run_lo = 0, run_hi = -2;  // empty
    for (int n = 0; n < changed_count_; ++n) {
      const CellCoord& at = changed_[n].cell;
      if (at.y < y - reach || at.y > y + reach) continue;
      const int lo = std::max(0, at.x - reach), hi = std::min(geo_.nx - 1, at.x + reach);
      if (lo > run_hi + 1) {
        if (run_hi >= run_lo) update_moves({run_lo, y, 0}, {run_hi, y, 0});
        run_lo = lo;
      }
      run_hi = std::max(run_hi, hi);
    }
    if (run_hi >= run_lo) update_moves({run_lo, y, 0}, {run_hi, y, 0});
  }
}

void GridMap::set_layers(int i, double distance) {
  const double d = std::min(distance, clearance_cap());
  clearance_[i] = static_cast<float>(d);
  std::uint8_t f = 0;
  if (d < safety_.robot_radius) f |= kForbidden;
  else if (d < safety_.risk_zone) f |= kRisky;
  flags_[i] = f;
}

// Each layer's planar distance (nearest_sq_in_layer, exact), and in 3D the
// least over the layers within k cells: a cell holds its sub-cells as a 2D
// mask over its whole height, so the distance from a centre to layer zz's
// obstacles is that layer's planar distance and a z part that depends on zz
// alone (half a cell short of the layers between, in sub-cells). That is
// the whole window's search, O(cells x (16 x k + k)) instead of
// O(cells x k^3). A 2D map is its one layer, with no z part.
void GridMap::update_layers_in(const CellCoord& lo, const CellCoord& hi, int k, double cap) {
  const int z0 = std::max(0, lo.z - k), z1 = std::min(geo_.nz - 1, hi.z + k);
  for (int zz = z0; zz <= z1; ++zz) nearest_sq_in_layer(lo, hi, k, zz);
  const double s = geo_.resolution / kSub;
  const int layer = geo_.nx * geo_.ny;
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        const int column = geo_.nx * y + x;
        std::int64_t best = std::numeric_limits<std::int64_t>::max();
        for (int zz = std::max(z0, z - k); zz <= std::min(z1, z + k); ++zz) {
          const std::int64_t dz = zz == z ? 0 : (zz > z ? zz - z : z - zz) * kSub - kSub / 2;
          best = std::min(best, best_sq_[layer * zz + column] + dz * dz);
        }
        set_layers(layer * z + column, std::min(std::sqrt(static_cast<double>(best)) * s, cap));
      }
}

// In sub-cell units (s = resolution / 16) a cell centre sits on a sub-cell
// corner, so the distance from it to a sub-cell splits into an x and a y part,
// each a whole number of sub-cells. For each sub-row J in the window, pass 1
// sweeps the row both ways and keeps, per cell, the x part to the nearest set
// sub-cell of that sub-row (row_dx_); pass 2 adds the y part for every cell
// row within the window and keeps the least (best_sq_). All in integers, so
// the result is the exact distance to the nearest sub-cell, O(cells x 16 x k).
void GridMap::nearest_sq_in_layer(const CellCoord& lo, const CellCoord& hi, int k, int z) {
  const int x0 = std::max(0, lo.x - k), x1 = std::min(geo_.nx - 1, hi.x + k);
  const int layer = geo_.nx * geo_.ny * z;
  // Farther than k cells in x is beyond the cap: such distances saturate here.
  const std::int32_t far = (k + 1) * kSub;
  const std::int64_t far2 = static_cast<std::int64_t>(far) * far * 2;
  for (int y = lo.y; y <= hi.y; ++y)
    std::fill(best_sq_ + layer + geo_.nx * y + lo.x, best_sq_ + layer + geo_.nx * y + hi.x + 1, far2);
  // Whether sub-rows j and j2 are the same in every cell of the window's row.
  auto sub_rows_alike = [&](int row, int j, int j2) {
    for (int x = x0; x <= x1; ++x)
      if (mask_[row + x].rows[j] != mask_[row + x].rows[j2]) return false;
    return true;
  };
  for (int yy = std::max(0, lo.y - k); yy <= std::min(geo_.ny - 1, hi.y + k); ++yy) {
    const int row = layer + geo_.nx * yy;
    bool any = false;
    for (int x = x0; x <= x1 && !any; ++x) any = state(row + x) == CellState::kOccupied;
    if (!any) continue;
    for (int j = 0, run_end = 1; j < kSub; j = run_end, run_end = j + 1) {
      // Sub-rows j..run_end-1 alike in every cell of the window (a wall of
      // whole cells is one run of 16): one row_dx_ serves them all, and each
      // centre row takes the run's sub-row nearest to it.
      while (run_end < kSub && sub_rows_alike(row, j, run_end)) ++run_end;
      auto bits_at = [&](int x) -> unsigned { return mask_[row + x].rows[j]; };  // zero unless occupied
      // Pass 1, left to right: the nearest set sub-column at or left of each centre.
      int last = -1;  // global sub-column, -1: none yet
      bool found = false;
      for (int x = x0; x <= hi.x; ++x) {
        const unsigned bits = bits_at(x);
        if (x >= lo.x) {
          const unsigned own_left = bits & 0x00FFU;
          const int nearest = own_left ? x * kSub + highest_bit(own_left) : last;
          row_dx_[x] = nearest >= 0 ? std::min(far, x * kSub + kSub / 2 - (nearest + 1)) : far;
          found = found || nearest >= 0;
        }
        if (bits) last = x * kSub + highest_bit(bits);
      }
      // ... and right to left: the nearer of the two wins.
      last = -1;
      for (int x = x1; x >= lo.x; --x) {
        const unsigned bits = bits_at(x);
        if (x <= hi.x) {
          const unsigned own_right = bits & 0xFF00U;
          const int nearest = own_right ? x * kSub + lowest_bit(own_right) : last;
          if (nearest >= 0) {
            row_dx_[x] = std::min(row_dx_[x], std::min(far, nearest - (x * kSub + kSub / 2)));
            found = true;
          }
        }
        if (bits) last = x * kSub + lowest_bit(bits);
      }
      if (!found) continue;
      // Pass 2: the run's distance to every cell centre of the rows within the window.
      const int first = yy * kSub + j, last_row = yy * kSub + run_end - 1;  // global sub-rows
      for (int y = std::max(lo.y, yy - k); y <= std::min(hi.y, yy + k); ++y) {
        const int centre = y * kSub + kSub / 2;
        // Sub-row s is centre - (s + 1) below the centre, s - centre above.
        const std::int64_t dy = last_row < centre ? centre - (last_row + 1) : first >= centre ? first - centre : 0;
        std::int64_t* best = best_sq_ + layer + geo_.nx * y;
        for (int x = lo.x; x <= hi.x; ++x) {
          const std::int64_t dx = row_dx_[x];
          best[x] = std::min(best[x], dx * dx + dy * dy);
        }
      }
    }
  }
}

void GridMap::update_moves(const CellCoord& lo, const CellCoord& hi) {
  const double radius = safety_.robot_radius;
  const int moves = is_3d() ? 10 : 8;
  for (int z = lo.z; z <= hi.z; ++z)
    for (int y = lo.y; y <= hi.y; ++y)
      for (int x = lo.x; x <= hi.x; ++x) {
        const CellCoord c{x, y, z};
        const int i = index(c);
        std::uint16_t bits = 0;
        for (int b = 0; b < moves && !forbidden(i); ++b) {
          const CellCoord n{x + kMoveOffsets[b][0], y + kMoveOffsets[b][1], z + kMoveOffsets[b][2]};
          if (!traversable(n)) continue;
          // Every point of the move is within half its length of one end, so
          // ends this clear need no further look.
          const double half = 0.5 * geo_.resolution * ((n.x != x && n.y != y) ? std::sqrt(2.0) : 1.0);
          const double ends = std::min(clearance_[i], clearance_[index(n)]);
          if (ends >= radius + half || segment_clear(cell_center(c), cell_center(n), radius))
            bits = static_cast<std::uint16_t>(bits | (1U << b));
        }
        moves_[i] = bits;
      }
}

double GridMap::nearest_obstacle_sqdist(const Vec3& p, const CellCoord& around, int k, double cap2) const {
  const int kz = is_3d() ? k : 0;
  double best = cap2;
  for (int z = std::max(0, around.z - kz); z <= std::min(geo_.nz - 1, around.z + kz); ++z) {
    for (int y = std::max(0, around.y - k); y <= std::min(geo_.ny - 1, around.y + k); ++y) {
      for (int x = std::max(0, around.x - k); x <= std::min(geo_.nx - 1, around.x + k); ++x) {
        const CellCoord c{x, y, z};
        if (state(index(c)) != CellState::kOccupied) continue;
        best = cell_sqdist(c, p, best);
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
  const CellCoord around{floor_index(local.x(), -1, geo_.nx), floor_index(local.y(), -1, geo_.ny),
                         is_3d() ? floor_index(local.z(), -1, geo_.nz) : 0};
  const double extent = std::max({geo_.nx, geo_.ny, geo_.nz}) + 1.0;
  const int k = static_cast<int>(std::min(std::ceil(cap / geo_.resolution), extent)) + 1;
  return std::sqrt(nearest_obstacle_sqdist(p, around, k, cap * cap));
}

bool GridMap::segment_near_cell(const Vec3& a, const Vec3& b, const CellCoord& cell, double r2) const {
  const double r = geo_.resolution, s = r / kSub;
  const Vec3 corner = geo_.origin + Vec3(cell.x * r, cell.y * r, is_3d() ? cell.z * r : 0.0);
  const Box3 whole{corner, corner + Vec3::Constant(r)};
  const SubMask& m = mask_[index(cell)];
  if (is_full(m)) return segment_box_sqdist(a, b, whole, is_3d()) < r2;
  // No part of the cell is nearer than the whole cell: one that is clearly
  // (beyond rounding) out of reach needs no look at its runs. Only in 2D,
  // where the distance is exact; 3D's ternary search is not that close.
  if (!is_3d() && segment_box_sqdist(a, b, whole, false) > r2 * (1.0 + 1e-6)) return false;
  // Each run of set sub-cells in a mask row is one box, and rows alike one
  // after the other share theirs (a wall's edge is one box, not 16): the
  // distance to two boxes that touch along a whole side is the distance to
  // their union.
  for (int j = 0, rows_alike = 1; j < kSub; j += rows_alike) {
    unsigned bits = m.rows[j];
    rows_alike = 1;
    while (j + rows_alike < kSub && m.rows[j + rows_alike] == m.rows[j]) ++rows_alike;
    while (bits) {
      const int first = lowest_bit(bits);
      const int length = std::countr_one(bits >> first);
      const Box3 run{Vec3(corner.x() + first * s, corner.y() + j * s, whole.lo.z()),
                     Vec3(corner.x() + (first + length) * s, corner.y() + (j + rows_alike) * s, whole.hi.z())};
      if (segment_box_sqdist(a, b, run, is_3d()) < r2) return true;
      bits &= ~(((1U << length) - 1U) << first);
    }
  }
  return false;
}

bool GridMap::segment_clear(const Vec3& a, const Vec3& b, double radius) const {
  if (!contains(a) || !contains(b)) return false;  // the map is a box: inside at both ends is inside throughout
  const double r = geo_.resolution;
  const double r2 = radius * radius;
  const Vec3 d = b - a;
  // A part of the segment far from every obstacle needs no look at cells: a
  // cell centre's clearance is its exact distance to the nearest obstacle
  // sub-cell, so every point within `reach` of it is farther than the
  // clearance minus reach (the margin covers the float the clearance is kept
  // in). Only while the layers match the cells.
  const bool layers_current = !stale_.valid;
  auto far_from_obstacles = [&](const Vec3& p0, const Vec3& p1) {
    Vec3 mid = 0.5 * (p0 + p1), half = 0.5 * (p1 - p0);
    const CellCoord c{floor_index((mid.x() - geo_.origin.x()) / r, 0, geo_.nx - 1),
                      floor_index((mid.y() - geo_.origin.y()) / r, 0, geo_.ny - 1),
                      is_3d() ? floor_index((mid.z() - geo_.origin.z()) / r, 0, geo_.nz - 1) : 0};
    Vec3 centre = cell_center(c);
    if (!is_3d()) centre.z() = mid.z() = half.z() = 0.0;  // 2D distances are planar
    const double reach = half.norm() + (mid - centre).norm();
    return clearance_[index(c)] >= (radius + reach) * (1.0 + 1e-6);
  };
  // Pieces of at most two cells keep each piece's search box small.
  const int pieces = std::max(1, static_cast<int>(std::ceil(d.norm() / (2.0 * r))));
  for (int piece = 0; piece < pieces; ++piece) {
    const Vec3 pa = a + d * (static_cast<double>(piece) / pieces);
    const Vec3 pb = a + d * (static_cast<double>(piece + 1) / pieces);
    if (layers_current) {
      const Vec3 pm = 0.5 * (pa + pb);
      if (far_from_obstacles(pa, pb) || (far_from_obstacles(pa, pm) && far_from_obstacles(pm, pb))) continue;
    }
    const Vec3 lo = (pa.cwiseMin(pb) - geo_.origin).array() - radius;
    const Vec3 hi = (pa.cwiseMax(pb) - geo_.origin).array() + radius;
    const int x0 = floor_index(lo.x() / r, 0, geo_.nx - 1), x1 = floor_index(hi.x() / r, 0, geo_.nx - 1);
    const int y0 = floor_index(lo.y() / r, 0, geo_.ny - 1), y1 = floor_index(hi.y() / r, 0, geo_.ny - 1);
    const int z0 = is_3d() ? floor_index(lo.z() / r, 0, geo_.nz - 1) : 0;
    const int z1 = is_3d() ? floor_index(hi.z() / r, 0, geo_.nz - 1) : 0;
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const CellCoord c{x, y, z};
          if (state(index(c)) == CellState::kOccupied && segment_near_cell(pa, pb, c, r2)) return false;
        }
  }
  return true;
}

double GridMap::clearance_at(const Vec3& p) const {
  const Vec3 local = (p - geo_.origin) / geo_.resolution - Vec3::Constant(0.5);
  const Lerp x = lerp_axis(local.x(), geo_.nx), y = lerp_axis(local.y(), geo_.ny);
  if (!is_3d()) return blend_plane(clearance_, geo_.nx, x, y);
  const Lerp z = lerp_axis(local.z(), geo_.nz);
  const int plane = geo_.nx * geo_.ny;
  return blend_plane(clearance_ + plane * z.lo, geo_.nx, x, y) * (1 - z.f) +
         blend_plane(clearance_ + plane * z.hi, geo_.nx, x, y) * z.f;
}

double GridMap::segment_risk_length(const Vec3& a, const Vec3& b, double enough) const {
  const double len = (b - a).norm();
  if (!(len > 0.0) || !std::isfinite(len)) return 0.0;
  // Quarter-cell samples; a segment longer than the grid is sampled no finer
  // than one across the grid (the bound also keeps the count an int).
  const int most = 4 * (geo_.nx + geo_.ny + geo_.nz);
  const double quarter_cells = len / (0.25 * geo_.resolution);  // > 0
  const int steps = quarter_cells > most ? most : ceil_count(quarter_cells);
  const double step_len = len / steps;
  const double zone = safety_.risk_zone;
  double risk = 0.0;
  if (is_3d()) {
    for (int i = 0; i < steps; ++i) {
      const Vec3 mid = a + (b - a) * ((i + 0.5) / steps);
      if (clearance_at(mid) < zone && (risk += step_len) > enough) break;
    }
    return risk;
  }
  // The planar clearance_at inline, with what every sample shares hoisted:
  // the same operations, so the same bits. Most of a path's pruning is here.
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  const double r = geo_.resolution;
  // The cells' clearance is a distance (capped), so it changes by at most
  // its distance between two centres; interpolated bilinearly, by at most
  // sqrt 2 times the distance between two points. A sample `gap` from the
  // zone's edge therefore vouches for the samples within gap / sqrt 2 of it:
  // they lie on the same side, and are counted without a look (the margin
  // covers the float the clearance is kept in). Only while the layers match
  // the cells, and for a segment between the outermost cell centres: nearer
  // the map's edge the interpolation is not continuous (lerp_axis between
  // the edge and the first centre); the same count as sampling every one.
  auto between_centres = [&](double v, double origin, int n) {
    const double margin = 1e-6 * r;
    return v >= origin + 0.5 * r + margin && v <= origin + (n - 0.5) * r - margin;
  };
  const bool vouching = !stale_.valid && between_centres(a.x(), geo_.origin.x(), geo_.nx) &&
                        between_centres(b.x(), geo_.origin.x(), geo_.nx) &&
                        between_centres(a.y(), geo_.origin.y(), geo_.ny) && between_centres(b.y(), geo_.origin.y(), geo_.ny);
  const double vouch_step = 1.41421356237309504880 * step_len;  // sqrt 2 * the samples' spacing
  // The samples looked at are a chain (where the next is depends on this
  // one's clearance) only through a branch: the processor goes on to the
  // next one while this one's clearance is still being worked out.
  int vouched_until = 0;  // samples before it lie on the side of the last one looked at
  bool in_zone = false;
  for (int i = 0; i < steps; ++i) {
    if (i >= vouched_until) {
      const double t = (i + 0.5) / steps;
      const Lerp x = lerp_axis((a.x() + dx * t - geo_.origin.x()) / r - 0.5, geo_.nx);
      const Lerp y = lerp_axis((a.y() + dy * t - geo_.origin.y()) / r - 0.5, geo_.ny);
      const double c = blend_plane(clearance_, geo_.nx, x, y);
      int alike = 1;  // this sample and the ones after it known to be on its side
      if (vouching) {
        const double gap = std::fabs(c - zone) - 1e-6 * (1.0 + std::fabs(c) + zone);
        if (gap > vouch_step) alike += static_cast<int>(std::min<double>(gap / vouch_step, steps - i - 1));
      }
      vouched_until = i + alike;
      in_zone = c < zone;
    }
    if (in_zone && (risk += step_len) > enough) return risk;
  }
  return risk;
}

void reverse(Vector<Vec3>& p) {
  for (std::size_t i = 0, j = p.size(); i + 1 < j; ++i, --j) {
    const Vec3 t = p[i];
    p[i] = p[j - 1];
    p[j - 1] = t;
  }
}

double polyline_length(const Vector<Vec3>& p) {
  double len = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) len += (p[i] - p[i - 1]).norm();
  return len;
}

}  // namespace dqp
