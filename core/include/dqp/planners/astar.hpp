#pragma once
// A* on the planning grid: 8-connected without corner cutting (octile
// heuristic) or 4-connected (Manhattan heuristic), over traversable cells, with
// the risk zone as a cost (a move into a risk-zone cell costs
// 1 + SafetyParams::risk_weight times its length). Both heuristics are consistent, so the first expansion of
// the goal is optimal. Fixed-capacity indexed binary heap and closed set.
#include <cstdint>

#include <dqp/capacity.hpp>
#include <dqp/indexed_heap.hpp>
#include <dqp/planners/planner.hpp>

namespace dqp {

struct AStarParams {
  bool eight_connected = true;
};

class AStarPlanner final : public Planner {
 public:
  AStarPlanner() = default;
  // The open list's order points at this object: a copy would order by the original's costs.
  AStarPlanner(const AStarPlanner&) = delete;
  AStarPlanner& operator=(const AStarPlanner&) = delete;

  AStarParams& params() { return params_; }
  const char* name() const override { return params_.eight_connected ? "astar" : "astar4"; }
  Status find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) override;
  std::size_t static_bytes() const override { return sizeof(*this); }

 private:
  double heuristic(const CellCoord& c, const CellCoord& goal, double res) const;
  bool before(int a, int b) const;
  // The open list's order: before(a, b).
  struct OpenOrder {
    const AStarPlanner* planner;
    bool operator()(int a, int b) const { return planner->before(a, b); }
  };
  struct CellKey {
    int operator()(int cell) const { return cell; }
  };

  AStarParams params_{};
  double g_[kMaxCells]{};
  double f_[kMaxCells]{};
  std::int32_t parent_[kMaxCells]{};
  IndexedHeap<std::int32_t, kMaxCells, CellKey, OpenOrder> open_{OpenOrder{this}};
  std::uint8_t state_[kMaxCells]{};  // 0 new, 1 open, 2 closed
};

}  // namespace dqp
