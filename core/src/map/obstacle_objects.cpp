#include <dqp/map/obstacle_objects.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dqp {

void ObstacleObjects::find(const GridMap& map, std::span<std::uint8_t> cell_mark,
                           std::span<std::int32_t> cell_queue) {
  const GridGeometry& g = map.geometry();
  const double res = g.resolution;
  count_ = 0;
  kept_ = 0;
  known_size_ = 0.0;
  is_3d_ = map.is_3d();
  width_ = g.nx * res;
  height_ = g.ny * res;
  const int cells = map.cell_count();
  if (cell_mark.size() < static_cast<std::size_t>(cells) || cell_queue.size() < static_cast<std::size_t>(cells)) {
    return;
  }
  std::fill(cell_mark.begin(), cell_mark.begin() + cells, std::uint8_t{0});
  const int piece_cells = std::max(1, static_cast<int>(std::lround(kMaxObstacleExtentM / res)));
  int known = 0;
  for (int seed = 0; seed < cells; ++seed) {
    known += map.state(seed) != CellState::kUnknown;
    if (cell_mark[seed] != 0 || map.state(seed) != CellState::kOccupied) continue;
    const int size = fill_object(map, seed, cell_mark, cell_queue);
    add_pieces(map, cell_queue.first(static_cast<std::size_t>(size)), piece_cells);
  }
  known_size_ = known * (is_3d_ ? res * res * res : res * res);
}

int ObstacleObjects::fill_object(const GridMap& map, int seed, std::span<std::uint8_t> cell_mark,
                                 std::span<std::int32_t> cell_queue) const {
  const int kz = is_3d_ ? 1 : 0;
  int head = 0, tail = 0;
  cell_queue[tail++] = seed;
  cell_mark[seed] = 1;
  while (head < tail) {
    const CellCoord c = map.coord(cell_queue[head++]);
    for (int z = c.z - kz; z <= c.z + kz; ++z) {
      for (int y = c.y - 1; y <= c.y + 1; ++y) {
        for (int x = c.x - 1; x <= c.x + 1; ++x) {
          const CellCoord o{x, y, z};
          if (!map.in_bounds(o)) continue;
          const int next = map.index(o);
          if (cell_mark[next] != 0 || map.state(next) != CellState::kOccupied) continue;
          cell_mark[next] = 1;
          cell_queue[tail++] = next;
        }
      }
    }
  }
  return tail;
}

void ObstacleObjects::add_pieces(const GridMap& map, std::span<std::int32_t> object, int piece_cells) {
  CellCoord lo = map.coord(object[0]);
  CellCoord hi = lo;
  for (const std::int32_t cell : object) {
    const CellCoord c = map.coord(cell);
    lo = {std::min(lo.x, c.x), std::min(lo.y, c.y), std::min(lo.z, c.z)};
    hi = {std::max(hi.x, c.x), std::max(hi.y, c.y), std::max(hi.z, c.z)};
  }
  const bool small = hi.x - lo.x < piece_cells && hi.y - lo.y < piece_cells && hi.z - lo.z < piece_cells;
  if (small) {
    add_piece(map, object);
    return;
  }
  // A larger object (a wall, a hedge, trees merged by coarse cells) is one
  // obstacle per tile of the fixed lattice it crosses: its cells sorted by
  // tile, each run of one tile a piece. A heap sort: no recursion on the
  // planner's stack, no memory, n log n.
  const GridGeometry& g = map.geometry();
  const int tiles_x = (g.nx + piece_cells - 1) / piece_cells;
  const int tiles_y = (g.ny + piece_cells - 1) / piece_cells;
  auto tile_of = [&](std::int32_t cell) {
    const CellCoord c = map.coord(cell);
    return (static_cast<long long>(c.z / piece_cells) * tiles_y + c.y / piece_cells) * tiles_x + c.x / piece_cells;
  };
  const auto by_tile = [&](std::int32_t a, std::int32_t b) { return tile_of(a) < tile_of(b); };
  std::make_heap(object.begin(), object.end(), by_tile);
  std::sort_heap(object.begin(), object.end(), by_tile);
  std::size_t begin = 0;
  for (std::size_t i = 1; i <= object.size(); ++i) {
    if (i < object.size() && tile_of(object[i]) == tile_of(object[begin])) continue;
    add_piece(map, object.subspan(begin, i - begin));
    begin = i;
  }
}

void ObstacleObjects::add_piece(const GridMap& map, std::span<const std::int32_t> cells) {
  ++count_;
  if (kept_ >= static_cast<int>(kMaxObstacles)) return;
  double sum_x = 0.0, sum_y = 0.0, sum_z = 0.0;
  for (const std::int32_t cell : cells) {
    const CellCoord c = map.coord(cell);
    sum_x += c.x;
    sum_y += c.y;
    sum_z += c.z;
  }
  // Cell (i, j, k)'s centre is (i + 0.5) * res from the origin corner.
  const double res = map.geometry().resolution;
  const double n = static_cast<double>(cells.size());
  centroid_[kept_++] = {static_cast<float>((sum_x / n + 0.5) * res), static_cast<float>((sum_y / n + 0.5) * res),
                        is_3d_ ? static_cast<float>((sum_z / n + 0.5) * res) : 0.0f};
}

double ObstacleObjects::density() const {
  // Each obstacle claims one piece of kMaxObstacleExtentM a side.
  const double piece = is_3d_ ? std::pow(kMaxObstacleExtentM, 3) : kMaxObstacleExtentM * kMaxObstacleExtentM;
  if (!(known_size_ > 0.0)) return 0.0;
  return std::min(1.0, count_ * piece / known_size_);
}

int ObstacleObjects::bucket_x(double x) const {
  return std::clamp(static_cast<int>(x / bucket_w_), 0, buckets_x_ - 1);
}

int ObstacleObjects::bucket_y(double y) const {
  return std::clamp(static_cast<int>(y / bucket_h_), 0, buckets_y_ - 1);
}

double ObstacleObjects::mean_nearest_spacing() {
  if (kept_ < 2) return 0.0;
  // About one object per bucket, and never more buckets than objects (the
  // bucket arrays hold kMaxObstacles + 1 starts).
  const double edge = std::sqrt(width_ * height_ / kept_);
  buckets_x_ = std::clamp(static_cast<int>(width_ / edge), 1, kept_);
  buckets_y_ = std::clamp(static_cast<int>(height_ / edge), 1, std::max(1, kept_ / buckets_x_));
  bucket_w_ = width_ / buckets_x_;
  bucket_h_ = height_ / buckets_y_;
  const int buckets = buckets_x_ * buckets_y_;

  // Counting sort by bucket: count, prefix sums, place (which moves each
  // start to its bucket's end), then shift the starts back.
  std::fill(bucket_start_, bucket_start_ + buckets + 1, 0);
  for (int k = 0; k < kept_; ++k) {
    ++bucket_start_[bucket_y(centroid_[k].y) * buckets_x_ + bucket_x(centroid_[k].x) + 1];
  }
  for (int b = 0; b < buckets; ++b) bucket_start_[b + 1] += bucket_start_[b];
  for (int k = 0; k < kept_; ++k) {
    bucket_item_[bucket_start_[bucket_y(centroid_[k].y) * buckets_x_ + bucket_x(centroid_[k].x)]++] = k;
  }
  for (int b = buckets; b > 0; --b) bucket_start_[b] = bucket_start_[b - 1];
  bucket_start_[0] = 0;

  double sum = 0.0;
  for (int k = 0; k < kept_; ++k) sum += nearest_to(k);
  return sum / kept_;
}

double ObstacleObjects::nearest_to(int object) const {
  const Centroid& p = centroid_[object];
  const int cx = bucket_x(p.x);
  const int cy = bucket_y(p.y);
  const double edge = std::min(bucket_w_, bucket_h_);
  const int max_ring = std::max(buckets_x_, buckets_y_);
  double best2 = std::numeric_limits<double>::infinity();
  auto visit = [&](int bx, int by) {
    if (bx < 0 || by < 0 || bx >= buckets_x_ || by >= buckets_y_) return;
    const int b = by * buckets_x_ + bx;
    for (int i = bucket_start_[b]; i < bucket_start_[b + 1]; ++i) {
      const int other = bucket_item_[i];
      if (other == object) continue;
      const double dx = centroid_[other].x - p.x;
      const double dy = centroid_[other].y - p.y;
      const double dz = centroid_[other].z - p.z;
      best2 = std::min(best2, dx * dx + dy * dy + dz * dz);
    }
  };
  for (int ring = 0; ring <= max_ring; ++ring) {
    // A bucket `ring` buckets away is at least (ring - 1) bucket edges away.
    const double reach = (ring - 1) * edge;
    if (ring > 0 && best2 <= reach * reach) break;
    for (int by = cy - ring; by <= cy + ring; ++by) {
      if (by == cy - ring || by == cy + ring) {
        for (int bx = cx - ring; bx <= cx + ring; ++bx) visit(bx, by);
      } else {
        visit(cx - ring, by);
        visit(cx + ring, by);
      }
    }
  }
  return std::sqrt(best2);
}

}  // namespace dqp
