#pragma once
// Fixed-capacity occupancy grid (2D when nz == 1, else 3D) with the safety
// layers every planner shares. Each occupied cell keeps where in it the
// obstacle is: a 16 x 16 sub-cell mask in x-y (the whole height of the cell
// in 3D), so the obstacles are known to 1/16 of a cell whatever grid the
// planner works on (docs/maps.md: the choice and its error bound).
//   clearance  distance from a cell centre to the nearest obstacle sub-cell
//              (exact, saturated a little beyond the largest safety distance);
//   forbidden  clearance < robot radius: the robot at the centre would touch
//              an obstacle; never entered;
//   risky      clearance < risk zone: allowed, but every planner pays for it;
//   moves      which straight moves to a neighbour centre keep the robot
//              radius clear of every obstacle (the planners' graph edges).
// Unknown cells count as free (the paper's optimistic assumption).
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>

#include <dqp/capacity.hpp>
#include <dqp/geometry.hpp>
#include <dqp/status.hpp>

namespace dqp {

enum class CellState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

struct CellCoord {
  int x = 0;
  int y = 0;
  int z = 0;
  friend bool operator==(const CellCoord&, const CellCoord&) = default;
};

// Moves along the axes from one cell to another.
inline int manhattan_distance(const CellCoord& a, const CellCoord& b) {
  return std::abs(a.x - b.x) + std::abs(a.y - b.y) + std::abs(a.z - b.z);
}

struct GridGeometry {
  int nx = 0;
  int ny = 0;
  int nz = 1;                     // 1: a 2D map, z is ignored by every distance
  double resolution = 1.0;        // cell edge in metres
  Vec3 origin = Vec3::Zero();     // world position of the outer corner of cell (0,0,0)
};

struct SafetyParams {
  double robot_radius = 0.4;      // paper: robot radius 0.4 m
  double risk_zone = 1.0;         // paper: 1 m security-module risk zone
  // What entering the risk zone costs, the same for every planner: a metre
  // inside it counts as 1 + risk_weight metres (Q-learning: a step counts as
  // 1 + risk_weight steps of discount). Penalised, never forbidden.
  double risk_weight = 0.25;
};

// Evidence of occupancy, log-odds in tenths of a nat (GridMap::evidence).
struct EvidenceModel {
  std::int8_t hit = 9;    // a return: log-odds of p = 0.71 (OctoMap: 0.7)
  std::int8_t miss = 4;   // a beam through: log-odds of p = 0.40 (OctoMap: 0.4)
  std::int8_t min = -20;  // clamps (p = 0.12 and 0.83): a cell seen occupied for long
  std::int8_t max = 16;   // is freed by the 4th scan that sees through it
};

class GridMap {
 public:
  // Sub-cells per cell edge of the obstacle mask.
  static constexpr int kSubCells = 16;
  using SubRow = std::uint16_t;  // one row of the mask, bit b = sub-column b (x grows with b)
  struct SubMask {
    SubRow rows[kSubCells];  // row j = sub-row j (y grows with j)
  };

  // Beyond these, distances squared or summed lose their meaning in float
  // and double: configure() refuses them.
  static constexpr double kMaxSafetyDistance = 1000.0;  // m: robot radius, risk zone, cell size
  // Every check is "closer than the radius": a radius of 0 would let a point
  // robot's cell centre sit inside an obstacle and its segments cross one.
  // A smaller radius is kept as this one, so even a point robot never touches.
  static constexpr double kMinRobotRadius = 1e-6;  // m
  static constexpr double kMaxOriginDistance = 1e9;     // m from the world origin

  // Sets the size and resets every cell to unknown. kCapacityExceeded when
  // nx*ny*nz > kMaxCells, kInvalidArgument for non-positive sizes, values
  // that are not finite, or beyond the limits above.
  Status configure(const GridGeometry& geometry, const SafetyParams& safety);

  const GridGeometry& geometry() const { return geo_; }
  const SafetyParams& safety() const { return safety_; }
  // The weight changes no layer, so it may change at any time.
  void set_risk_weight(double w) { safety_.risk_weight = w; }
  // A new robot radius (within the limits configure() checks): every layer
  // is recomputed at the next update_layers().
  Status set_robot_radius(double radius);
  double resolution() const { return geo_.resolution; }
  int cell_count() const { return count_; }
  bool is_3d() const { return geo_.nz > 1; }

  bool in_bounds(const CellCoord& c) const {
    return c.x >= 0 && c.y >= 0 && c.z >= 0 && c.x < geo_.nx && c.y < geo_.ny && c.z < geo_.nz;
  }
  int index(const CellCoord& c) const { return c.x + geo_.nx * (c.y + geo_.ny * c.z); }
  CellCoord coord(int index) const {
    return {index % geo_.nx, (index / geo_.nx) % geo_.ny, index / (geo_.nx * geo_.ny)};
  }
  // False when p lies outside the map (in 2D only x and y are looked at).
  [[nodiscard]] bool world_to_cell(const Vec3& p, CellCoord& out) const;
  bool contains(const Vec3& p) const;
  Vec3 cell_center(const CellCoord& c) const;
  Vec3 cell_center(int index) const { return cell_center(coord(index)); }

  GridMap() = default;
  // Copies the cells in use only (a snapshot costs what the map holds, not
  // what the board could hold).
  GridMap(const GridMap& other) { *this = other; }
  GridMap& operator=(const GridMap& other);

  CellState state(int index) const { return static_cast<CellState>(state_[index]); }
  // kOccupied: the whole cell is an obstacle. Free or unknown clears its mask.
  void set_state(const CellCoord& c, CellState s);
  void fill(CellState s);
  int occupied_count() const { return occupied_; }
  // An obstacle at point p (a LIDAR return): its sub-cell is marked and its
  // cell becomes occupied. Says what was new; a point outside the map is ignored.
  enum class Added : std::uint8_t { kNothing, kSubCell, kCell };
  Added add_obstacle_point(const Vec3& p);
  // An obstacle filling the x-y box [x0, x1] x [y0, y1] (a map pixel): every
  // sub-cell the box's interior overlaps is marked (a box edge that falls on
  // a sub-cell edge marks nothing beyond it). The part outside the map is ignored.
  void add_obstacle_box(double x0, double y0, double x1, double y1);
  const SubMask& mask(int index) const { return mask_[index]; }

  // Evidence: what the sensor has said of each cell, so that the map changes
  // its mind when the world does (docs/maps.md, "A map that changes its
  // mind"). Log-odds of occupancy in tenths of a nat, clamped, as OctoMap
  // keeps them; each scan counts once per cell, a return winning over a beam
  // that passes (observe in that order: all returns, then all passes). A
  // return makes its cell occupied at once (from no less than even odds: a new
  // obstacle is believed at the first sight, a spurious one is cleared by the
  // next few scans); a beam through a cell lowers its evidence, and an
  // occupied cell whose evidence falls to even odds is freed: its sub-cell
  // geometry is cleared and its layers follow at the next update_layers().
  // Cells no beam reaches keep their state. Obstacles set from a map (set_state,
  // fill, add_obstacle_box/point) start at the clamp: a map file's wall takes
  // as many scans seen empty to clear as a wall seen for long.
  static constexpr EvidenceModel kEvidence{};
  // What the evidence costs a map of this board (budget bytes.evidence):
  // one byte of evidence and one of which scan last saw the cell.
  static constexpr std::size_t kEvidenceBytes = 2 * kMaxCells;
  std::int8_t evidence(int index) const { return evidence_[index]; }
  // Starts the observations of one scan.
  void begin_scan();
  // A return at p in this scan: its sub-cell is marked and its cell occupied;
  // the cell's evidence rises once per scan. A point outside the map is ignored.
  Added observe_return(const Vec3& p);
  // A beam of this scan passed through cell c (not ending there), entering
  // at `in` and leaving at `out`. An occupied cell's evidence falls only when
  // the beam crosses its obstacle (a marked sub-cell): one that passes beside
  // a thin wall in the same cell says nothing against the wall.
  enum class Passed : std::uint8_t { kNothing, kSeenFree, kFreed };
  Passed observe_pass(const CellCoord& c, const Vec3& in, const Vec3& out);

  // Recomputes the safety layers where cells changed since the last call.
  void update_layers();
  bool layers_current() const { return !stale_.valid; }

  float clearance(int index) const { return clearance_[index]; }
  bool forbidden(int index) const { return (flags_[index] & kForbidden) != 0; }
  bool risky(int index) const { return (flags_[index] & kRisky) != 0; }
  // A cell a planner may stand in: inside the map and not forbidden.
  bool traversable(const CellCoord& c) const { return in_bounds(c) && !forbidden(index(c)); }
  // True when both cells are traversable and the straight move between their
  // centres keeps the robot radius from every obstacle. (dx, dy, dz) is one
  // of the planners' moves: the four axis and four diagonal moves in x-y, or
  // +-z in 3D; any other offset is false.
  // The bit of moves_ for a move: 0-3 the x-y axis moves (+x, -x, +y, -y),
  // 4-7 the diagonals (++, +-, -+, --), 8 and 9 up and down; -1 for no move.
  static constexpr int move_bit(int dx, int dy, int dz) {
    constexpr int kPlanar[3][3] = {{7, 1, 6}, {3, -1, 2}, {5, 0, 4}};  // [dx + 1][dy + 1]
    if (dz != 0) return dx == 0 && dy == 0 && (dz == 1 || dz == -1) ? (dz == 1 ? 8 : 9) : -1;
    return dx < -1 || dx > 1 || dy < -1 || dy > 1 ? -1 : kPlanar[dx + 1][dy + 1];
  }
  bool move_clear(const CellCoord& from, int dx, int dy, int dz = 0) const {
    const int bit = move_bit(dx, dy, dz);
    return bit >= 0 && in_bounds(from) && ((moves_[index(from)] >> bit) & 1U) != 0;
  }
  // Every move_clear answer of one cell at once, bit move_bit(d) for move d
  // (for planners that tabulate their moves).
  std::uint16_t clear_moves(int index) const { return moves_[index]; }

  // Exact distance from p to the nearest obstacle sub-cell, or `cap` if none is closer.
  double point_clearance(const Vec3& p, double cap) const;
  // True when every point of segment a-b is inside the map and at least
  // `radius` from every obstacle sub-cell (exact, not sampled).
  bool segment_clear(const Vec3& a, const Vec3& b, double radius) const;
  // Length of a-b lying inside the risk zone (sampled at a quarter cell).
  // Stops at the first sample that takes it past `enough` and returns that
  // (for a caller that only asks whether it exceeds a bound).
  double segment_risk_length(const Vec3& a, const Vec3& b,
                             double enough = std::numeric_limits<double>::infinity()) const;
  // Clearance interpolated between cell centres (cheap, approximate; for
  // soft costs. Hard checks use point_clearance / segment_clear).
  double clearance_at(const Vec3& p) const;

  // The forbidden/risky flags as one byte per cell (for planners that diff maps).
  std::uint8_t flags(int index) const { return flags_[index]; }

 private:
  struct Box {
    bool valid = false;
    CellCoord lo{};
    CellCoord hi{};
    void add(const CellCoord& c);
  };
  static constexpr std::uint8_t kForbidden = 1;
  static constexpr std::uint8_t kRisky = 2;

  // A cell whose obstacle changed since the layers were last computed:
  // `grew` when sub-cells were only added (its neighbours' clearance can
  // only fall, which is cheap to apply), else anything (recomputed).
  struct ChangedCell {
    CellCoord cell{};
    bool grew = false;
  };
  // The changes update_layers applies cell by cell; more than this in one
  // update (or a change of the whole map) and it recomputes the stale box.
  static constexpr int kMaxChangedCells = 512;

  double clearance_cap() const;
  int window_cells() const;
  void mark_stale(const CellCoord& c, bool grew);
  void mark_all_stale();
  // update_layers over the whole box of the changes (the stale box grown by
  // the clearance window), or only around each changed cell.
  void update_stale_box();
  void update_changed_cells();
  // Lowers the clearance of the cells within k of changed cell `at` to their
  // distance from its obstacle, where that is nearer: exact for sub-cells
  // that were only added.
  void lower_clearance_near(const CellCoord& at, int k, double cap);
  // update_moves on every cell within `reach` of a changed cell, each once.
  void update_moves_near_changes(int reach);
  // Marks the sub-cell of p in cell c (inside the map); what was new.
  Added mark_point(const CellCoord& c, const Vec3& p);
  // True when segment a-b (within cell c) crosses a marked sub-cell of it.
  bool crosses_mask(const CellCoord& c, const Vec3& a, const Vec3& b) const;
  // Clearance and flags of cell i from its distance to the nearest obstacle.
  void set_layers(int i, double distance);
  // The layers of the cells in box lo-hi from the obstacles within k cells.
  void update_layers_in(const CellCoord& lo, const CellCoord& hi, int k, double cap);
  // best_sq_ of layer z's cells in the x-y box lo-hi: the squared distance,
  // in sub-cells, from each centre to the nearest set sub-cell of layer z
  // within k cells in x and y (saturated beyond).
  void nearest_sq_in_layer(const CellCoord& lo, const CellCoord& hi, int k, int z);
  void update_moves(const CellCoord& lo, const CellCoord& hi);
  double box_sqdist(const CellCoord& cell, const Vec3& p) const;
  // Squared distance from p to the obstacle in occupied cell `cell`, or
  // `best` when that is not farther.
  double cell_sqdist(const CellCoord& cell, const Vec3& p, double best) const;
  // Smallest squared distance from p to an obstacle within k cells of
  // `around` (k in z too for 3D maps), or `cap2` when none is closer.
  double nearest_obstacle_sqdist(const Vec3& p, const CellCoord& around, int k, double cap2) const;
  // Whether the obstacle of occupied cell `cell` comes nearer than sqrt(r2)
  // to segment a-b (distances exact in 2D; in 3D by ternary search, the
  // distance being convex).
  bool segment_near_cell(const Vec3& a, const Vec3& b, const CellCoord& cell, double r2) const;

  GridGeometry geo_{};
  SafetyParams safety_{};
  int count_ = 0;
  int occupied_ = 0;
  Box stale_{};
  ChangedCell changed_[kMaxChangedCells]{};
  int changed_count_ = 0;  // above kMaxChangedCells: too many, the box is recomputed
  std::uint8_t state_[kMaxCells]{};
  std::uint8_t flags_[kMaxCells]{};
  std::uint16_t moves_[kMaxCells]{};  // bit move_bit(d) set: the move d from this cell is clear
  float clearance_[kMaxCells]{};
  SubMask mask_[kMaxCells]{};  // all zero unless the cell is occupied
  std::int8_t evidence_[kMaxCells]{};
  // Which scan last observed each cell: its number (1..127) times two, plus
  // one when that was a return.
  std::uint8_t observed_[kMaxCells]{};
  std::uint8_t scan_number_ = 0;
  // update_layers' scratch in 2D, in sub-cell units: the least squared
  // distance so far of each cell, and one sub-row's x distances.
  std::int64_t best_sq_[kMaxCells]{};
  std::int32_t row_dx_[kMaxCells]{};
};

}  // namespace dqp
