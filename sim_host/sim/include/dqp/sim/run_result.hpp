#pragma once
// What one plan or fly run did, as bench summarises it. plan and fly build it
// from their own state; bench adds what it measures around a run. Between
// processes (bench's workers, --merge's shards) it travels as JSON, written
// and read through the one field list below, so no reader picks fields out of
// a report by name.
#include <nlohmann/json.hpp>
#include <vector>

namespace dqp::sim {

// One plan of a run (a mission has several).
struct PlanSample {
  double plan_ms = 0.0;
  int episodes = 0;
};

// Checkpointed retraining of a Q-learning plan (plan --efficiency).
struct EfficiencySample {
  bool measured = false;        // the plan was retrained
  bool greedy_path = false;     // the greedy walk after all the episodes reached the goal, clear of the truth
  int episodes = 0;             // used by the plan
  int enough = 0;               // the fewest after which the greedy path is, and stays, within 5 % of its final length
  int checkpoint_stride = 0;
  double ratio() const { return enough > 0 ? static_cast<double>(episodes) / enough : 0.0; }
};

// The callgrind count of a run's plans (bench --instructions).
struct InstructionSample {
  bool counted = false;
  std::vector<double> per_plan;
  bool same_result = true;      // the run under valgrind planned and flew the same
};

struct RunResult {
  int exit_code = 0;
  bool planned = false;         // false: refused before it planned (the report's end_reason says why)
  double length_m = 0.0;        // the flown (fly) or the trajectory's (plan) length
  double min_clearance_m = 0.0; // of the flown or planned trajectory to the truth
  int collisions = 0;           // fly: with the static world
  int mover_collisions_uav = 0;   // fly: with movers, the UAV's doing
  int mover_collisions_mover = 0; // fly: with movers, a mover ran into it
  double mission_s = 0.0;       // fly: simulated time to the end
  int replans = 0;              // fly
  bool from_best_episode = false;  // plan: the best training episode, not the greedy walk
  double plan_ms_mean = 0.0, plan_ms_max = 0.0;
  std::vector<PlanSample> plans;
  int plan_jobs = 0;            // fly: plan jobs timed for CPU (a retried plan's attempts are one)
  double cpu_ms_per_plan = 0.0; // fly, when plan_jobs > 0: the planner thread's CPU per job
  double static_bytes = 0.0;    // the planner's and map's fixed storage
  long peak_rss_kb = 0;         // bench: the run's process; 0 where /proc does not say
  EfficiencySample efficiency;
  InstructionSample instructions;
};

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(PlanSample, plan_ms, episodes)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(EfficiencySample, measured, greedy_path, episodes, enough,
                                                checkpoint_stride)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(InstructionSample, counted, per_plan, same_result)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(RunResult, exit_code, planned, length_m, min_clearance_m, collisions,
                                                mover_collisions_uav, mover_collisions_mover, mission_s, replans, from_best_episode, plan_ms_mean, plan_ms_max, plans, plan_jobs,
                                                cpu_ms_per_plan, static_bytes, peak_rss_kb, efficiency, instructions)

}  // namespace dqp::sim
