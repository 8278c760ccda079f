#pragma once
// What Q-learning's warm start needs to know of the table it keeps: the map
// it was trained on (geometry, goal, each cell's safety flags) and the time
// its goal reward pays for. A replan on the same map and goal re-initialises
// only the cells whose flags changed and their neighbours.
//
// Fixed capacity: a byte per cell (kMaxCells). remember() and mark_changed()
// cost the map's cells.
#include <cstdint>

#include <dqp/capacity.hpp>
#include <dqp/map/grid_map.hpp>

namespace dqp {

class QWarmStart {
 public:
  // The table holds nothing a plan may start from.
  void forget() {
    valid_ = false;
    goal_time_ = 0.0;
  }
  // The table was trained on `map` towards `goal`.
  void remember(const GridMap& map, int goal);
  // The next plan, on `map` towards `goal`, may start from the table.
  bool possible(const GridMap& map, int goal) const;
  // Marks in `mark` (one byte per cell, cleared first) every cell whose
  // safety flags changed since remember(), and the cells next to it (their
  // moves lead into it).
  void mark_changed(const GridMap& map, std::uint8_t* mark) const;

  // The time the table's goal reward pays for (QPlanner::train), 0: none yet.
  double goal_time() const { return goal_time_; }
  void set_goal_time(double t) { goal_time_ = t; }

 private:
  bool valid_ = false;
  double goal_time_ = 0.0;
  GridGeometry geometry_{};
  int goal_ = -1;
  std::uint8_t flags_[kMaxCells]{};
};

}  // namespace dqp
