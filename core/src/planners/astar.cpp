#include <dqp/planners/astar.hpp>

#include <algorithm>
#include <cmath>

namespace dqp {

namespace {

constexpr double kSqrt2 = 1.41421356237309504880;
constexpr int kMoves[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};

}  // namespace

double AStarPlanner::heuristic(const CellCoord& c, const CellCoord& goal, double res) const {
  const double dx = std::abs(c.x - goal.x), dy = std::abs(c.y - goal.y), dz = std::abs(c.z - goal.z);
  if (!params_.eight_connected) return (dx + dy + dz) * res;
  // Octile distance in the plane, plus the vertical steps (3D moves stay axis-aligned in z).
  return (std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy) + dz) * res;
}

// Smaller f first; on equal f the larger g (closer to the goal), then the
// smaller cell index: deterministic, and fewer expansions on plateaus.
bool AStarPlanner::before(int a, int b) const {
  if (f_[a] != f_[b]) return f_[a] < f_[b];
  if (g_[a] != g_[b]) return g_[a] > g_[b];
  return a < b;
}

void AStarPlanner::sift_up(int pos) {
  const int cell = heap_[pos];
  while (pos > 0) {
    const int parent = (pos - 1) / 2;
    if (!before(cell, heap_[parent])) break;
    heap_[pos] = heap_[parent];
    heap_pos_[heap_[pos]] = pos;
    pos = parent;
  }
  heap_[pos] = cell;
  heap_pos_[cell] = pos;
}

void AStarPlanner::sift_down(int pos) {
  const int cell = heap_[pos];
  for (;;) {
    int child = 2 * pos + 1;
    if (child >= heap_size_) break;
    if (child + 1 < heap_size_ && before(heap_[child + 1], heap_[child])) ++child;
    if (!before(heap_[child], cell)) break;
    heap_[pos] = heap_[child];
    heap_pos_[heap_[pos]] = pos;
    pos = child;
  }
  heap_[pos] = cell;
  heap_pos_[cell] = pos;
}

void AStarPlanner::heap_push_or_decrease(int cell) {
  if (heap_pos_[cell] < 0) {
    heap_[heap_size_] = cell;
    heap_pos_[cell] = heap_size_;
    ++heap_size_;
  }
  sift_up(heap_pos_[cell]);
}

int AStarPlanner::heap_pop() {
  const int top = heap_[0];
  heap_pos_[top] = -1;
  --heap_size_;
  if (heap_size_ > 0) {
    heap_[0] = heap_[heap_size_];
    heap_pos_[heap_[0]] = 0;
    sift_down(0);
  }
  return top;
}

Status AStarPlanner::find_path(const PlanInput& in, Rng& /*rng: A* is deterministic*/, Polyline& raw,
                               PlanReport& report) {
  const GridMap& map = in.map;
  const int n = map.cell_count();
  const double res = map.resolution();
  std::fill(state_, state_ + n, std::uint8_t{0});
  std::fill(heap_pos_, heap_pos_ + n, -1);
  heap_size_ = 0;
  const int start = map.index(in.start_cell);
  const int goal = map.index(in.goal_cell);
  g_[start] = 0.0;
  f_[start] = heuristic(in.start_cell, in.goal_cell, res);
  parent_[start] = -1;
  state_[start] = 1;
  heap_push_or_decrease(start);
  // The planar moves (axis first), then up and down in 3D.
  const int planar = params_.eight_connected ? 8 : 4;
  const int moves = planar + (map.is_3d() ? 2 : 0);
  report.expanded_nodes = 0;

  while (heap_size_ > 0) {
    const int cur = heap_pop();
    state_[cur] = 2;
    ++report.expanded_nodes;
    if (cur == goal) break;
    const CellCoord c = map.coord(cur);
    for (int m = 0; m < moves; ++m) {
      const int dx = m < planar ? kMoves[m][0] : 0;
      const int dy = m < planar ? kMoves[m][1] : 0;
      const int dz = m < planar ? 0 : (m == planar ? 1 : -1);
      const CellCoord nc{c.x + dx, c.y + dy, c.z + dz};
      if (!map.traversable(nc)) continue;
      const bool diagonal = dx != 0 && dy != 0;
      // No corner cutting: both cells beside a diagonal move must be free.
      if (diagonal && (!map.traversable({c.x + dx, c.y, c.z}) || !map.traversable({c.x, c.y + dy, c.z}))) continue;
      if (!map.move_clear(c, dx, dy, dz)) continue;  // the move itself keeps the robot radius
      const int next = map.index(nc);
      if (state_[next] == 2) continue;
      const double length = (diagonal ? kSqrt2 : 1.0) * res;
      const double step = length * (map.risky(next) ? 1.0 + map.safety().risk_weight : 1.0);
      const double g = g_[cur] + step;
      if (state_[next] == 1 && g >= g_[next]) continue;
      g_[next] = g;
      f_[next] = g + heuristic(nc, in.goal_cell, res);
      parent_[next] = cur;
      state_[next] = 1;
      heap_push_or_decrease(next);
    }
  }
  if (state_[goal] != 2) return Status::kNoPath;
  report.best_cost = g_[goal];
  // Walk back from the goal, then reverse into start..goal order.
  raw.clear();
  if (!raw.push_back(in.goal)) return Status::kCapacityExceeded;
  for (int cell = goal; cell >= 0; cell = parent_[cell])
    if (!raw.push_back(map.cell_center(cell))) return Status::kCapacityExceeded;
  if (!raw.push_back(in.start)) return Status::kCapacityExceeded;
  reverse(raw);
  return Status::kOk;
}

}  // namespace dqp
