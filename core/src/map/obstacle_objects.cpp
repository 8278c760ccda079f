#include "dqp/map/obstacle_objects.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace dqp {

void ObstacleObjects::find(const GridMap& map, std::span<std::uint8_t> cell_mark,
                           std::span<std::int32_t> cell_queue) {
  const GridGeometry& g = map.geometry();
  const double res = g.resolution;
  count_ = 0;
  kept_ = 0;
  sub_cells_ = 0;
  cell_count_ = map.cell_count();
  width_ = g.nx * res;
  height_ = g.ny * res;
  const int cells = map.cell_count();
  if (cell_mark.size() < static_cast<std::size_t>(cells) || cell_queue.size() < static_cast<std::size_t>(cells)) {
    return;
  }
  std::fill(cell_mark.begin(), cell_mark.begin() + cells, std::uint8_t{0});
  const bool is_3d = map.is_3d();
  const int kz = is_3d ? 1 : 0;
  for (int seed = 0; seed < cells; ++seed) {
    if (cell_mark[seed] != 0 || map.state(seed) != CellState::kOccupied) continue;
    // Flood fill of one object; its cells' mean coordinate is its centroid.
    double sum_x = 0.0, sum_y = 0.0, sum_z = 0.0;
    int head = 0, tail = 0;
    cell_queue[tail++] = seed;
    cell_mark[seed] = 1;
    while (head < tail) {
      const int cell = cell_queue[head++];
      const CellCoord c = map.coord(cell);
      sum_x += c.x;
      sum_y += c.y;
      sum_z += c.z;
      for (const GridMap::SubRow row : map.mask(cell).rows) sub_cells_ += std::popcount(row);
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
    if (kept_ < static_cast<int>(kMaxObstacles)) {
      // Cell (i, j, k)'s centre is (i + 0.5) * res from the origin corner.
      centroid_[kept_++] = {static_cast<float>((sum_x / tail + 0.5) * res),
                            static_cast<float>((sum_y / tail + 0.5) * res),
                            is_3d ? static_cast<float>((sum_z / tail + 0.5) * res) : 0.0f};
    }
    ++count_;
  }
}

double ObstacleObjects::area_fraction() const {
  if (cell_count_ == 0) return 0.0;
  constexpr double kSubCellsPerCell = GridMap::kSubCells * GridMap::kSubCells;
  return static_cast<double>(sub_cells_) / (kSubCellsPerCell * cell_count_);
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
