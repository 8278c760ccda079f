#pragma once
// Instructions per plan, counted by callgrind (valgrind): the paper's CPU
// column as a number that does not depend on the machine's speed or load.
//
// bench --instructions K counts the first K seeds of each planner a second
// time: this dqp-sim runs again under valgrind with the very command line it
// was given (so every option means what it meant to the timed run) and a task
// in its environment (kTaskVariable): that run plans one (planner, seed) in
// process and writes its report to a file. Callgrind collects only inside a
// plan (dqp::run_plan_job in a mission, dqp::plan_path on the known map) and
// writes one count per plan (per plan job: a job's retried attempts are one
// plan, as in the CPU ms per plan).
//
// The OMPL peers' time limits are wall-clock: under valgrind's slowdown
// (20-100x) a plan would be cut short. RRTConnect stops at its first
// solution, so its limit is raised 100x for the count and the count is that
// of the native plan. The anytime peers (RRT*, Informed RRT*, BIT*) plan until
// their limit whatever the machine: they have no instruction count of their
// own and are not counted (their CPU ms per plan is their limit).
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace dqp::sim {

inline constexpr const char* kTaskVariable = "DQP_BENCH_COUNT_TASK";

// Whether a planner's instructions per plan can be counted (see above).
bool instructions_countable(const std::string& planner);

// Plans (planner, seed) again under callgrind and returns
// {"per_plan": [...], "mean": M, "plans": N, "length_m": what that run
// flew or planned, null if nothing}. The planners are deterministic for a
// seed, but the run under valgrind is another process on an emulated CPU (the
// C library picks some routines by the CPU's features, and valgrind's CPU has
// fewer): the caller compares what it planned with its own run. Throws
// InputError when valgrind is missing or fails, or counts a different number
// of plans than that run reports.
nlohmann::json count_plan_instructions(const std::string& planner, std::uint64_t seed, bool fly);

// In the run under valgrind: the task it was started for.
struct CountTask {
  std::string planner;  // as the counted run names it (an OMPL limit raised)
  std::uint64_t seed = 0;
  std::string report_path;
};
std::optional<CountTask> counting_task();

}  // namespace dqp::sim
