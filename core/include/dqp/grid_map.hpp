#pragma once
// Fixed-capacity occupancy grid (2D when nz == 1, else 3D) with the safety
// layers every planner shares:
//   clearance  distance from a cell centre to the nearest occupied cell (exact,
//              saturated a little beyond the largest safety distance);
//   forbidden  clearance < robot radius (the inflation): never entered;
//   risky      clearance < risk zone: allowed, but every planner pays for it.
// Unknown cells count as free (the paper's optimistic assumption).
#include <cstdint>

#include "dqp/capacity.hpp"
#include "dqp/geometry.hpp"
#include "dqp/status.hpp"

namespace dqp {

enum class CellState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

struct CellCoord {
  int x = 0;
  int y = 0;
  int z = 0;
  friend bool operator==(const CellCoord&, const CellCoord&) = default;
};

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

class GridMap {
 public:
  // Beyond these, distances squared or summed lose their meaning in float
  // and double: configure() refuses them.
  static constexpr double kMaxSafetyDistance = 1000.0;  // m: robot radius, risk zone, cell size
  static constexpr double kMaxOriginDistance = 1e9;     // m from the world origin

  // Sets the size and resets every cell to unknown. kCapacityExceeded when
  // nx*ny*nz > kMaxCells, kInvalidArgument for non-positive sizes, values
  // that are not finite, or beyond the limits above.
  Status configure(const GridGeometry& geometry, const SafetyParams& safety);

  const GridGeometry& geometry() const { return geo_; }
  const SafetyParams& safety() const { return safety_; }
  // The weight changes no layer, so it may change at any time.
  void set_risk_weight(double w) { safety_.risk_weight = w; }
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
  bool world_to_cell(const Vec3& p, CellCoord& out) const;
  bool contains(const Vec3& p) const;
  Vec3 cell_center(const CellCoord& c) const;
  Vec3 cell_center(int index) const { return cell_center(coord(index)); }

  CellState state(int index) const { return static_cast<CellState>(state_[index]); }
  void set_state(const CellCoord& c, CellState s);
  void fill(CellState s);
  int occupied_count() const { return occupied_; }

  // Recomputes the safety layers where cells changed since the last call.
  void update_layers();
  bool layers_current() const { return !stale_.valid; }

  float clearance(int index) const { return clearance_[index]; }
  bool forbidden(int index) const { return (flags_[index] & kForbidden) != 0; }
  bool risky(int index) const { return (flags_[index] & kRisky) != 0; }
  // A cell a planner may stand in: inside the map and not forbidden.
  bool traversable(const CellCoord& c) const { return in_bounds(c) && !forbidden(index(c)); }

  // Exact distance from p to the nearest occupied cell, or `cap` if none is closer.
  double point_clearance(const Vec3& p, double cap) const;
  // True when every point of segment a-b is inside the map and at least
  // `radius` from every occupied cell (exact, not sampled).
  bool segment_clear(const Vec3& a, const Vec3& b, double radius) const;
  // Length of a-b lying inside the risk zone (sampled at a quarter cell).
  double segment_risk_length(const Vec3& a, const Vec3& b) const;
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

  double clearance_cap() const;
  int window_cells() const;
  // Clearance and flags of cell i from its squared distance to the nearest occupied cell.
  void set_layers(int i, double sqdist);
  void update_layers_2d(const CellCoord& lo, const CellCoord& hi, int k, double cap);
  double box_sqdist(const CellCoord& cell, const Vec3& p) const;
  // Smallest squared distance from p to an occupied cell within k cells of
  // `around` (k in z too for 3D maps), or `cap2` when none is closer.
  double nearest_occupied_sqdist(const Vec3& p, const CellCoord& around, int k, double cap2) const;

  GridGeometry geo_{};
  SafetyParams safety_{};
  int count_ = 0;
  int occupied_ = 0;
  Box stale_{};
  std::uint8_t state_[kMaxCells]{};
  std::uint8_t flags_[kMaxCells]{};
  float clearance_[kMaxCells]{};
  // update_layers' scratch in 2D: the x of the nearest occupied cell in the
  // same row within the window, or -1.
  std::int32_t nearest_x_[kMaxCells]{};
};

}  // namespace dqp
