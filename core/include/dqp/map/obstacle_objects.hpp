#pragma once
// The obstacles of a map as objects: each connected group of occupied cells
// (8-connected in 2D, 26-connected in 3D) is one obstacle, known by its
// centroid. This is what the environment complexity counts and spaces
// (docs/dynamic-iterations.md): a wall or a tree is one obstacle, however
// many cells it covers at the grid's resolution.
//
// Memory: only what it holds (kMaxObstacles centroids and their bucket grid)
// and the per-cell scratch its caller lends to find(). Allocates nothing.
#include <cstdint>
#include <span>

#include "dqp/capacity.hpp"
#include "dqp/map/grid_map.hpp"

namespace dqp {

class ObstacleObjects {
 public:
  // Finds the objects of `map` and their centroids. `cell_mark` and
  // `cell_queue` are scratch of at least map.cell_count() entries (their
  // contents are overwritten); with fewer, nothing is found and count() is 0.
  // Objects beyond kMaxObstacles are counted but keep no centroid.
  // Cost: one pass over the cells plus a flood fill of the occupied ones.
  void find(const GridMap& map, std::span<std::uint8_t> cell_mark, std::span<std::int32_t> cell_queue);

  int count() const { return count_; }
  // Share of the map the obstacles cover, from their sub-cell masks (so a
  // thin wall counts its own area, not the whole cells it touches).
  double area_fraction() const;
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
  int bucket_x(double x) const;
  int bucket_y(double y) const;
  double nearest_to(int object) const;

  int count_ = 0;
  int kept_ = 0;  // objects with a centroid: min(count_, kMaxObstacles)
  long long sub_cells_ = 0;  // obstacle sub-cells of every object
  int cell_count_ = 0;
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
