#pragma once
// One plan, start to finish, for any planner: validate the endpoints, run the
// planner, then the shared refinement (refine.hpp). And the one table that maps
// planner names (the CLI's --planner values) to planners.
#include <cstddef>
#include <cstdint>

#include <dqp/planners/astar.hpp>
#include <dqp/planners/planner.hpp>
#include <dqp/planners/pso.hpp>
#include <dqp/planners/q_planner.hpp>
#include <dqp/trajectory/refine.hpp>
#include <dqp/planners/rrt.hpp>

namespace dqp {

enum class PlannerKind { kDynamicQ, kFixedQ, kAStar, kAStar4, kRrt, kPso };

struct PlannerSpec {
  PlannerKind kind = PlannerKind::kDynamicQ;
  int episodes = 0;  // fixed-q:N
};

// Whether the planner learns (Q-learning: episodes, a window, iteration efficiency).
constexpr bool is_q_learning(PlannerKind kind) { return kind == PlannerKind::kDynamicQ || kind == PlannerKind::kFixedQ; }

// Parses "dynamic-q", "fixed-q:300", "astar", "astar4", "rrt", "pso". False for anything else.
[[nodiscard]] bool parse_planner(const char* text, PlannerSpec& out);
// The accepted names, comma separated, for error messages and --help.
const char* planner_names();

struct PlanOutput {
  Polyline raw;
  Polyline pruned;
  Trajectory trajectory;
  PlanReport report;
};

// One instance of every planner plus the refiner: the storage a caller owns
// (a static object on the vehicle; the simulator allocates it once).
class PlannerSet {
 public:
  // The planner for spec, configured for it (fixed/dynamic policy, episodes,
  // A* connectivity).
  Planner& select(const PlannerSpec& spec);

  QPlanner q;
  AStarPlanner astar;
  RrtPlanner rrt;
  PsoPlanner pso;
  PathRefiner refiner;
};

// What one plan holds, in bytes: the planner object, the map, the refiner and
// the output (PlanReport::static_bytes).
std::size_t plan_static_bytes(const Planner& planner);

// kStartInvalid / kGoalInvalid when an endpoint is outside the map or closer to
// an obstacle than the robot radius; kInvalidArgument when the map's layers are
// stale. 2D maps plan at the map's z (the mission adds the flight height).
// With a deadline the planner returns the best it has when it passes
// (report.deadline_cut), or kNoPath when it has nothing.
Status plan_path(Planner& planner, PathRefiner& refiner, const GridMap& map, const Vec3& start, const Vec3& goal,
                 std::uint64_t seed, const RefineParams& refine, PlanOutput& out, const Deadline* deadline = nullptr);

}  // namespace dqp
