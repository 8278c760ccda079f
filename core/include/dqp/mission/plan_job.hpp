#pragma once
// One plan as a unit of work that can run elsewhere than where it was asked
// for: the mission fills a PlanJob (a snapshot of the map, the starts to try,
// the goal, the seed, a deadline), an executor runs run_plan_job() on it, and
// the mission reads the result once the executor says it has finished.
//
// The hand-over is the executor's business: InlineExecutor runs the job at
// once on the caller's thread (simulated time, tests); the vehicle's node runs
// it on a planner thread (hal/), so setpoints keep flowing while it plans.
// While a job runs, the mission touches none of its inputs or outputs.
#include <cstddef>
#include <cstdint>

#include <dqp/capacity.hpp>
#include <dqp/clock.hpp>
#include <dqp/planners/planning.hpp>

namespace dqp {

struct PlanJob {
  static constexpr std::size_t kMaxStarts = kMaxPlanStarts;  // the board file's max_plan_starts
  // Inputs.
  const GridMap* map = nullptr;  // a snapshot: the live map keeps taking scans meanwhile
  Planner* planner = nullptr;
  PathRefiner* refiner = nullptr;
  PlanOutput* out = nullptr;
  RefineParams refine{};
  Vec3 goal = Vec3::Zero();
  std::uint64_t seed = 1;        // attempt k plans with seed + k
  int max_attempts = 1;          // a plan that finds no path is retried with the next seed
  // Starts in order of preference: the first that is not too close to an
  // obstacle is planned from.
  Vec3 starts[kMaxStarts];
  std::size_t start_count = 0;
  Deadline deadline{};           // over all attempts
  const Clock* clock = nullptr;  // to time the plan (none: 0 ms)
  // Outputs.
  Status status = Status::kNoPath;
  std::size_t used_start = 0;    // index into starts of the plan in `out`
  int attempts = 0;
  double plan_ms = 0.0;
  bool deadline_cut = false;
};

// Plans: for each attempt, tries the starts in order until one is valid.
// Cost: that of the planner times the attempts (each bounded by the deadline).
void run_plan_job(PlanJob& job);

class PlanExecutor {
 public:
  // Starts the job; the caller leaves it alone until finished() says so.
  virtual void start(PlanJob& job) = 0;
  // Whether the job last started has finished (true when none was started).
  virtual bool finished() = 0;

 protected:
  ~PlanExecutor() = default;
};

// Runs the job on the caller's thread, inside start().
class InlineExecutor final : public PlanExecutor {
 public:
  void start(PlanJob& job) override { run_plan_job(job); }
  bool finished() override { return true; }
};

}  // namespace dqp
