#pragma once
// The simulator's ground truth: a 2D raster (0.1 m for the built-in worlds,
// the file's own resolution for ROS and MovingAI maps). Planning grids, LIDAR
// rays and collision judgements are all taken from it, so every map source is
// handled by one code path.
#include <cstdint>
#include <string>
#include <vector>

#include <dqp/geometry.hpp>
#include <dqp/map/grid_map.hpp>

namespace dqp::sim {

enum class Truth : std::uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

class TruthMap {
 public:
  // The largest raster the simulator holds (16 MB): 409.6 m square at the
  // built-in worlds' 0.1 m; every loader checks a file's size against it
  // before allocating or reading pixels.
  static constexpr long long kMaxPixels = 4096LL * 4096LL;

  TruthMap() = default;
  // Throws InputError over kMaxPixels.
  TruthMap(int width, int height, double resolution, double origin_x, double origin_y);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }
  double origin_x() const { return origin_x_; }
  double origin_y() const { return origin_y_; }
  double size_x() const { return width_ * resolution_; }
  double size_y() const { return height_ * resolution_; }

  Truth at(int px, int py) const { return static_cast<Truth>(cells_[static_cast<std::size_t>(py) * width_ + px]); }
  void set(int px, int py, Truth t) { cells_[static_cast<std::size_t>(py) * width_ + px] = static_cast<std::uint8_t>(t); }
  bool inside(double x, double y) const;
  // Occupied, or outside the map.
  bool blocked(double x, double y) const;

  // Exact distance from (x, y) to the nearest occupied pixel, capped at `cap`.
  double clearance(double x, double y, double cap) const;
  // Distance along a ray to the first occupied pixel or the map edge, at most max_range.
  double raycast(double x, double y, double angle, double max_range) const;

  // An all-unknown planning grid covering this map at `resolution` (what a UAV
  // starts with). Throws InputError when it would exceed the core's capacity.
  void configure_grid(double resolution, const SafetyParams& safety, GridMap& grid) const;
  // The planning grid at `resolution`: every occupied truth pixel is an
  // obstacle box in it (so a cell is occupied when any pixel in it is, and
  // knows where); a cell is unknown when a pixel in it is, else free. Throws InputError when the
  // grid would exceed the core's capacity.
  void to_grid(double resolution, const SafetyParams& safety, GridMap& grid) const;

  // How a planning grid's obstacles agree with the truth: its occupied
  // cells, and of them those whose square, grown by a sub-cell, holds no
  // occupied pixel (obstacles that are not there: LIDAR noise, or something
  // that has gone).
  struct ObstacleAgreement {
    int obstacle_cells = 0;
    int free_in_truth = 0;
  };
  ObstacleAgreement obstacle_agreement(const GridMap& grid) const;

 private:
  int width_ = 0;
  int height_ = 0;
  double resolution_ = 0.1;
  double origin_x_ = 0.0;
  double origin_y_ = 0.0;
  std::vector<std::uint8_t> cells_;
};

// Throws InputError naming `origin` unless width x height pixels (counted in
// floating point, so any claim can be checked) fit TruthMap::kMaxPixels.
void check_truth_size(double width, double height, const std::string& origin);

}  // namespace dqp::sim
