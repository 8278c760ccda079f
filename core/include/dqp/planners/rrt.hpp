#pragma once
// RRT (the paper's baseline): uniform samples over the map with a goal bias,
// steer by at most the expansion distance, keep a node when the segment to it
// is collision-free (exact segment check against the inflated obstacles),
// stop when the goal is reachable from a new node. The risk zone is left to
// the shared refinement. Fixed-capacity tree; nearest neighbour by scan.
#include <cstdint>

#include <dqp/capacity.hpp>
#include <dqp/planners/planner.hpp>

namespace dqp {

struct RrtParams {
  double goal_bias = 0.05;     // paper: sample rate 5 %
  double expansion_m = 5.0;    // paper: expansion distance 5 m
  int iterations = 5000;       // paper: 5000
};

class RrtPlanner final : public Planner {
 public:
  RrtParams& params() { return params_; }
  const char* name() const override { return "rrt"; }
  Status find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) override;
  std::size_t static_bytes() const override { return sizeof(*this); }

 private:
  RrtParams params_{};
  Vec3 node_[kMaxTree]{};
  std::int32_t parent_[kMaxTree]{};
};

}  // namespace dqp
