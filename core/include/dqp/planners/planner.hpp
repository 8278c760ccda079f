#pragma once
// The one interface every planner implements (Q-learning, A*, RRT, PSO) and
// the report they fill.
#include <cstddef>
#include <cstdint>

#include <dqp/capacity.hpp>
#include <dqp/clock.hpp>
#include <dqp/geometry.hpp>
#include <dqp/map/grid_map.hpp>
#include <dqp/planners/complexity.hpp>
#include <dqp/rng.hpp>
#include <dqp/static_vector.hpp>
#include <dqp/status.hpp>
#include <dqp/trajectory/trajectory.hpp>

namespace dqp {

// The planner's report, and the refinement's (its lengths, trajectory/trajectory.hpp).
struct PlanReport : RefineReport {
  Status status = Status::kNoPath;
  bool ok() const { return status == Status::kOk; }
  // Q-learning
  int episodes = 0;
  int window = 0;                 // W: episodes the reward must be stable over (dynamic)
  bool converged = false;         // dynamic: stopped because the reward was stable
  ComplexityTerms complexity;     // dynamic: the window's terms as this plan computed them (complexity.complexity: the raw value)
  bool from_best_episode = false; // Q: the greedy rollout failed, the path is the best training episode
  bool deadline_cut = false;      // the plan's deadline ended the search early
  bool step_cap = false;          // Q: training ended at QParams::max_total_steps
  bool abandoned = false;         // Q: an episode reached its step limit and training was given up (paper mode)
  long long training_steps = 0;   // Q: moves made in training, all episodes (not counting replay)
  long long q_updates = 0;        // Q: values computed: one per training step, replayed step and sweep backup, but for repeated_steps
  long long repeated_steps = 0;   // Q: of training_steps, those of episodes repeated without recomputing (QPlanner::repeat_episode)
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
    static_cast<RefineReport&>(*this) = RefineReport{};
    episodes = window = 0;
    converged = false;
    from_best_episode = false;
    deadline_cut = false;
    step_cap = false;
    abandoned = false;
    training_steps = 0;
    q_updates = 0;
    repeated_steps = 0;
    complexity = ComplexityTerms{};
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
  virtual Status find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) = 0;
  virtual std::size_t static_bytes() const = 0;

 protected:
  // Not virtual on purpose: planners are never deleted through this interface,
  // and a virtual destructor would pull operator delete into the core.
  ~Planner() = default;
};

}  // namespace dqp
