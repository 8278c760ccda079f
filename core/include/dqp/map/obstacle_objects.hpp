#pragma once
// The obstacles of a map: each connected group of occupied cells (8-connected
// in 2D, 26-connected in 3D) that fits in kMaxObstacleExtentM a side is one
// obstacle (a tree, a box, a person); a larger group (a wall) is one obstacle
// per tile of that size it crosses, on a fixed lattice from the map's origin.
// Each is known by its centroid. This is what the environment complexity
// counts and spaces (docs/dynamic-iterations.md). The count depends on what
// the map holds, not on the cell size, and a wall seen from one side by a
// LIDAR counts as the whole wall does.
//
// Memory: only what it holds (kMaxObstacles centroids and their bucket grid)
// and the per-cell scratch its caller lends to find(). Allocates nothing.
#include <cstdint>
#include <span>

#include <dqp/capacity.hpp>
#include <dqp/map/grid_map.hpp>

namespace dqp {

// The largest obstacle counted once, m: about a tree, a box or a person with
// room around them. A wall counts once per this length.
inline constexpr double kMaxObstacleExtentM = 2.0;

class ObstacleObjects {
 public:
  // Finds the objects of `map` and their centroids. `cell_mark` and
  // `cell_queue` are scratch of at least map.cell_count() entries (their
  // contents are overwritten); with fewer, nothing is found and count() is 0.
  // Objects beyond kMaxObstacles are counted but keep no centroid.
  // Cost: one pass over the cells plus a flood fill of the occupied ones.
  void find(const GridMap& map, std::span<std::uint8_t> cell_mark, std::span<std::int32_t> cell_queue);

  int count() const { return count_; }
  // The cells the map knows (free or occupied), m^2 (m^3 in 3D): the size of
  // the environment identified so far; the whole map when it was loaded.
  double known_size() const { return known_size_; }
  // Obstacles per tile of kMaxObstacleExtentM a side of the known area
  // (volume in 3D), at most 1.
  double density() const;
  // More objects than kMaxObstacles: the centroids cover the first ones only.
  bool overflow() const { return count_ > kept_; }

  // Mean distance from each object's centroid to the nearest other object's
  // centroid, metres (xyz in 3D, xy in 2D); 0 with fewer than two objects.
  // Undefined meaning after overflow(): callers should not rely on it then.
  // Cost: a nearest-neighbour search over a uniform bucket grid holding about
  // one object per bucket: close to linear in the objects for any layout.
  double mean_nearest_spacing();

 private:
  struct Centroid {
    float x, y, z;  // metres from the map's origin corner
  };
  // Flood-fills the object of `seed` into cell_queue; returns its cell count.
  int fill_object(const GridMap& map, int seed, std::span<std::uint8_t> cell_mark,
                  std::span<std::int32_t> cell_queue) const;
  // Counts the object (its cells, reordered) as one obstacle or one per tile.
  void add_pieces(const GridMap& map, std::span<std::int32_t> object, int piece_cells);
  void add_piece(const GridMap& map, std::span<const std::int32_t> cells);
  int bucket_x(double x) const;
  int bucket_y(double y) const;
  double nearest_to(int object) const;

  int count_ = 0;
  int kept_ = 0;  // objects with a centroid: min(count_, kMaxObstacles)
  bool is_3d_ = false;
  double known_size_ = 0.0;  // m^2, m^3 in 3D
  double width_ = 0.0;   // map extent in x, m
  double height_ = 0.0;  // map extent in y, m
  int buckets_x_ = 0;
  int buckets_y_ = 0;
  double bucket_w_ = 0.0;  // m
  double bucket_h_ = 0.0;
  Centroid centroid_[kMaxObstacles]{};
  // Counting sort of the objects by bucket (x-y): the objects of bucket b are
  // bucket_item_[bucket_start_[b] .. bucket_start_[b + 1]).
  std::int32_t bucket_start_[kMaxObstacles + 1]{};
  std::int32_t bucket_item_[kMaxObstacles]{};
};

}  // namespace dqp
