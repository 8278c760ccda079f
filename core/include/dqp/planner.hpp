#pragma once
// The one interface every planner implements (Q-learning, A*, RRT, PSO), the
// report they fill and the trajectory the shared post-processing returns.
#include <cstddef>
#include <cstdint>

#include "dqp/capacity.hpp"
#include "dqp/clock.hpp"
#include "dqp/geometry.hpp"
#include "dqp/grid_map.hpp"
#include "dqp/rng.hpp"
#include "dqp/static_vector.hpp"
#include "dqp/status.hpp"

namespace dqp {

struct TrajectorySample {
  Vec3 position = Vec3::Zero();
  double s = 0.0;          // arc length from the start, m
  double heading = 0.0;    // yaw of the tangent, rad (x east = 0, counter-clockwise)
  double curvature = 0.0;  // 1/m
  bool known = true;       // false where the sample lies in a cell never observed
};
using Trajectory = StaticVector<TrajectorySample, kMaxPath>;

struct PlanReport {
  Status status = Status::kNoPath;
  bool ok() const { return status == Status::kOk; }
  double path_length_m = 0.0;     // smoothed trajectory
  double raw_length_m = 0.0;      // what the planner itself returned
  double pruned_length_m = 0.0;   // after line-of-sight pruning
  double unknown_length_m = 0.0;  // part of the trajectory through unobserved cells
  int spline_fallback_segments = 0;  // spline pieces replaced by the pruned polyline
  // Q-learning
  int episodes = 0;
  int window = 0;                 // W: episodes the reward must be stable over (dynamic)
  bool converged = false;         // dynamic: stopped because the reward was stable
  double complexity = 0.0;        // raw value of the paper's complexity formula
  bool from_best_episode = false; // Q: the greedy rollout failed, the path is the best training episode
  bool deadline_cut = false;      // the plan's deadline ended the search early
  bool step_cap = false;          // Q: training ended at QParams::max_total_steps
  long long training_steps = 0;   // Q: moves made in training, all episodes (not counting replay)
  StaticVector<float, kMaxEpisodes> rewards;  // total reward of every episode
  // A*, RRT, PSO
  int expanded_nodes = 0;
  int tree_size = 0;
  int iterations = 0;
  double best_cost = 0.0;
  std::size_t static_bytes = 0;   // storage of the planner object, the map and the output

  // Back to the defaults in place (a PlanReport is too large for a stack temporary).
  void clear() {
    status = Status::kNoPath;
    path_length_m = raw_length_m = pruned_length_m = unknown_length_m = 0.0;
    spline_fallback_segments = 0;
    episodes = window = 0;
    converged = false;
    from_best_episode = false;
    deadline_cut = false;
    step_cap = false;
    training_steps = 0;
    complexity = 0.0;
    rewards.clear();
    expanded_nodes = tree_size = iterations = 0;
    best_cost = 0.0;
    static_bytes = 0;
  }
};

// What a planner sees: a map with current layers, validated endpoints.
struct PlanInput {
  const GridMap& map;
  Vec3 start;
  Vec3 goal;
  CellCoord start_cell;
  CellCoord goal_cell;
  const Deadline* deadline = nullptr;  // none: run to the planner's own caps
  bool deadline_expired() const { return deadline != nullptr && deadline->expired(); }
};

class Planner {
 public:
  virtual const char* name() const = 0;
  // Writes a collision-free polyline from in.start to in.goal (both included)
  // into `raw`, or returns why not. Fills the planner-specific report fields.
  virtual Status find_path(const PlanInput& in, Rng& rng, Polyline& raw, PlanReport& report) = 0;
  virtual std::size_t static_bytes() const = 0;

 protected:
  // Not virtual on purpose: planners are never deleted through this interface,
  // and a virtual destructor would pull operator delete into the core.
  ~Planner() = default;
};

}  // namespace dqp
