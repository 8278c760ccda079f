#pragma once
// Q-learning's move model on one map: the action set of a plan (the 2D moves
// with diagonals, 8; the axis moves, 4 in 2D and 6 in 3D), each action's
// change of the cell index, length and discount, and, tabulated once per
// plan, which moves each cell allows. Training, the sweeps and the rollout
// look a move up in one byte instead of turning the cell index into
// coordinates at every step.
//
// Fixed capacity: a byte per cell (kMaxCells). configure() costs the actions;
// tabulate() every cell of the map once.
#include <cstdint>

#include <dqp/capacity.hpp>
#include <dqp/map/grid_map.hpp>

namespace dqp {

class QMoves {
 public:
  static constexpr int kMaxActions = 8;

  // The plan's action set on `map` and each action's index change, length and
  // discounts: gamma^length outside the risk zone (plain gamma for an axis
  // move, so paper mode is exactly Plannie's update), gamma^(length * (1 +
  // risk_weight)) inside it.
  void configure(const GridMap& map, bool diagonal_moves, double gamma, double risk_weight);
  // Which moves each cell of `map` allows: inside the map, not into a
  // forbidden cell, keeping the robot radius (GridMap::move_clear), and for a
  // diagonal both cells beside it free (no corner cutting). N: count().
  template <int N>
  void tabulate(const GridMap& map);

  int count() const { return count_; }
  // The action's step in cells (dx, dy, dz).
  const int* step(int action) const { return steps_[action]; }
  bool allowed(int state, int action) const { return ((allowed_[state] >> action) & 1U) != 0; }
  // Where an allowed move leads; the cell a move into `state` came from is
  // state - offset(action).
  int next_of(int state, int action) const { return state + offset_[action]; }
  int offset(int action) const { return offset_[action]; }
  // offset * 8 + action: a move and its action in one int (QPlanner::greedy_move).
  int tag(int action) const { return tag_[action]; }
  // In steps: 1, or sqrt(2) for a diagonal.
  double length(int action) const { return length_[action]; }
  // The time, in steps, of the quickest route with these moves on an empty
  // grid from `from` to a cell beside `goal` (0 there and at the goal): the
  // discounting the value of `from` pays in free space, the move into the
  // goal being paid by the goal reward itself. Octile with the diagonals,
  // Manhattan with the axis moves.
  double free_time_before_goal(const CellCoord& from, const CellCoord& goal) const;
  double discount(int action, bool risky_next) const { return risky_next ? gamma_risky_[action] : gamma_free_[action]; }
  // Every action's discount for a move into `next`: the same for every move
  // into one cell, so a sweep looks it up once per cell.
  const double* discounts_into(const GridMap& map, int next) const {
    return map.risky(next) ? gamma_risky_ : gamma_free_;
  }

 private:
  int count_ = 4;
  const int (*steps_)[3] = nullptr;
  int offset_[kMaxActions]{};
  int tag_[kMaxActions]{};
  static_assert(kMaxActions <= 8, "tag_ keeps the action in 3 bits");
  int move_bit_[kMaxActions]{};  // action -> its GridMap::move_bit
  double length_[kMaxActions]{};
  double gamma_free_[kMaxActions]{};
  double gamma_risky_[kMaxActions]{};
  std::uint8_t allowed_[kMaxCells]{};  // bit a set: action a may be taken from the cell
};

}  // namespace dqp
