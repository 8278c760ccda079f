#pragma once
// Helpers shared by the dqp-sim subcommands (plan, fly, bench); the planner
// and safety options themselves are shared with dqp-node (planner_options.hpp; through CLI11: planner_options_cli.hpp).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <dqp/host/options_cli.hpp>
#include <dqp/sim/world.hpp>

namespace dqp::sim {

// Start and goal from the options or the map's defaults, checked to lie inside
// the map. Throws InputError.
void resolve_endpoints(const MapSource& src, const std::string& start_opt, const std::string& goal_opt, Vec3& start,
                       Vec3& goal);

// When a plan or a mission found no way: whether the grid is its cause. A*
// on the truth at `resolution` with `safety`, then at finer cells (down to
// 5 cm, within the board's cells): "; ... --resolution R opens it" when a
// finer grid connects start and goal, "" when this one already does.
std::string grid_hint(const MapSource& src, host::PlannerSetup& setup, const SafetyParams& safety, double resolution, const Vec3& start,
                      const Vec3& goal);

// The end of plan's, fly's and bench's --help: how the clearance options
// combine, and which options make a run depend on more than its seed.
inline constexpr const char* kClearanceAndDeterminismHelp =
    "Clearances: no path comes closer to an obstacle than --robot-radius (missions: --robot-radius + --margin, room "
    "for tracking error); the pruning's shortcuts keep 5 cm more (--prune-margin); beyond that, --risk-zone metres "
    "cost --risk-weight more per metre (a preference, not a rule).\n"
    "Determinism: the same options and --seed give the same result on every run and machine, except with "
    "--charge-plan-time or --plan-deadline-ms (they read the wall clock), over --bus (real time), and with the "
    "ompl-* planners (time-limited).";

// What made a result, for reports a script reads later: the command line as
// given (set once by main), the commit of the source tree it was built from,
// and the machine (host name, CPU model, cores, kernel).
void set_command_line(int argc, char** argv);
const std::vector<std::string>& command_line();
const char* source_commit();  // generated at build time (source_version.cmake)
nlohmann::json machine_description();

}  // namespace dqp::sim
