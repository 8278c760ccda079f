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

Status AStarPlanner::find_path(const PlanInput& in, Rng& /*rng: A* is deterministic*/, Vector<Vec3>& raw,
                               PlanReport& report) {
  const GridMap& map = in.map;
  const int n = map.cell_count();
  const double res = map.resolution();
  std::fill(state_, state_ + n, std::uint8_t{0});
  open_.clear();
  const int start = map.index(in.start_cell);
  const int goal = map.index(in.goal_cell);
  g_[start] = 0.0;
  f_[start] = heuristic(in.start_cell, in.goal_cell, res);
  parent_[start] = -1;
  state_[start] = 1;
  open_.push(start);
  // The planar moves (axis first), then up and down in 3D.
  const int planar = params_.eight_connected ? 8 : 4;
  const int moves = planar + (map.is_3d() ? 2 : 0);
  report.expanded_nodes = 0;

  while (!open_.empty()) {
    const int cur = open_.pop();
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
      if (state_[next] == 1) {
        open_.raise(next);  // a cheaper way to an open cell
      } else {
        state_[next] = 1;
        open_.push(next);
      }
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
