#include <dqp/planners/q_moves.hpp>

#include <algorithm>
#include <cstdlib>

#include <dqp/detmath.hpp>

namespace dqp {

namespace {

// Action sets. Axis moves first: +x, -x, +y, -y (+z, -z); Plannie's MazeEnv
// numbers them +y, -y, -x, +x (a relabelling: docs/q-learning.md).
constexpr int kSteps3d[QMoves::kMaxActions][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
constexpr int kSteps2dDiagonal[QMoves::kMaxActions][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},  {0, -1, 0},
                                                          {1, 1, 0}, {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0}};

// The action set of a plan with `count` actions: 8 are the 2D moves with
// diagonals, 4 (2D) and 6 (3D) the axis moves.
constexpr const int (*action_steps(int count))[3] { return count == 8 ? kSteps2dDiagonal : kSteps3d; }

}  // namespace

void QMoves::configure(const GridMap& map, bool diagonal_moves, double gamma, double risk_weight) {
  const bool diagonal = diagonal_moves && !map.is_3d();
  count_ = map.is_3d() ? 6 : (diagonal ? 8 : 4);
  steps_ = action_steps(count_);
  constexpr double kSqrt2 = 1.41421356237309504880;
  const GridGeometry& g = map.geometry();
  for (int a = 0; a < count_; ++a) {
    offset_[a] = steps_[a][0] + g.nx * (steps_[a][1] + g.ny * steps_[a][2]);
    tag_[a] = offset_[a] * 8 + a;
    move_bit_[a] = GridMap::move_bit(steps_[a][0], steps_[a][1], steps_[a][2]);
    const bool is_diagonal = steps_[a][0] != 0 && steps_[a][1] != 0;
    length_[a] = is_diagonal ? kSqrt2 : 1.0;
    gamma_free_[a] = is_diagonal ? detmath::pow(gamma, kSqrt2) : gamma;
    gamma_risky_[a] = detmath::pow(gamma, length_[a] * (1.0 + risk_weight));
  }
}

double QMoves::free_time_before_goal(const CellCoord& from, const CellCoord& goal) const {
  constexpr double kSqrt2 = 1.41421356237309504880;
  const int dx = std::abs(from.x - goal.x), dy = std::abs(from.y - goal.y), dz = std::abs(from.z - goal.z);
  if (count_ != 8) return std::max(0, dx + dy + dz - 1);
  // The quickest empty-grid route ends with a diagonal whenever it has one.
  const int diagonal = std::min(dx, dy), straight = std::max(dx, dy) - diagonal;
  if (diagonal == 0) return std::max(0, straight - 1);
  return kSqrt2 * (diagonal - 1) + straight;
}

template <int N>
void QMoves::tabulate(const GridMap& map) {
  // The steps known at compile time: the bounds checks fold into a compare
  // each. It runs over every cell at every plan.
  constexpr const int(*steps)[3] = action_steps(N);
  const GridGeometry& g = map.geometry();
  for (int z = 0; z < g.nz; ++z) {
    for (int y = 0; y < g.ny; ++y) {
      for (int x = 0; x < g.nx; ++x) {
        const int cell = map.index({x, y, z});
        const std::uint16_t clear = map.clear_moves(cell);  // the move itself keeps the robot radius
        unsigned bits = 0;
#pragma GCC unroll 8
        for (int a = 0; a < N; ++a) {
          const int dx = steps[a][0], dy = steps[a][1], dz = steps[a][2];
          if (!map.in_bounds({x + dx, y + dy, z + dz})) continue;
          if (map.forbidden(next_of(cell, a)) || ((clear >> move_bit_[a]) & 1U) == 0) continue;
          // The two cells beside a diagonal, inside the map since its end is.
          if (dx != 0 && dy != 0 && (map.forbidden(cell + dx) || map.forbidden(cell + dy * g.nx))) continue;
          bits |= 1U << a;
        }
        allowed_[cell] = static_cast<std::uint8_t>(bits);
      }
    }
  }
}

template void QMoves::tabulate<4>(const GridMap&);
template void QMoves::tabulate<6>(const GridMap&);
template void QMoves::tabulate<8>(const GridMap&);

}  // namespace dqp
