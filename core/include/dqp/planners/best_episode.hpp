#pragma once
// Q-learning's best-episode fallback: the cells of the quickest episode that
// reached the goal, from start to goal with every loop cut, for a path when
// the greedy rollout over the table finds none (QParams::best_episode_fallback).
//
// Fixed capacity: kMaxPath cells, and each map cell's place in them. keep()
// costs the episode's length; clear() the kept cells'.
#include <cstdint>

#include <dqp/capacity.hpp>
#include <dqp/geometry.hpp>
#include <dqp/map/grid_map.hpp>
#include <dqp/static_vector.hpp>
#include <dqp/status.hpp>

namespace dqp {

class BestEpisode {
 public:
  void clear();
  bool empty() const { return cells_.empty(); }
  const Vector<std::int32_t>& cells() const { return cells_; }

  // Keeps the episode whose states before each of its `steps` steps are
  // `trace`[0 .. steps) (packed state * 8 + action; a bump repeats a state),
  // ending at `goal`. An episode longer than the trace's `trace_capacity` (its
  // beginning is gone) or, loops cut, than kMaxPath cells is not kept: then
  // empty().
  void keep(const std::uint32_t* trace, std::size_t trace_capacity, int steps, int goal);

  // start, the kept cells' centres, goal; kNoPath when none is kept.
  [[nodiscard]] Status path(const GridMap& map, const Vec3& start, const Vec3& goal, Vector<Vec3>& raw) const;

 private:
  [[nodiscard]] bool visit(int cell);

  StaticVector<std::int32_t, kMaxPath> cells_;
  std::int32_t place_[kMaxCells]{};  // index + 1 in cells_, 0 if absent
};

}  // namespace dqp
