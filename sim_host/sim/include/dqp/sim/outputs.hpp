#pragma once
// What the subcommands write: report JSON fields of a plan, trajectory CSV,
// and the plan picture. One place, so plan, fly and bench agree.
#include <nlohmann/json.hpp>
#include <fstream>
#include <string>
#include <vector>

#include <dqp/host/input_file.hpp>

#include <dqp/planners/planning.hpp>
#include <dqp/sim/svg.hpp>
#include <dqp/sim/truth_map.hpp>

namespace dqp::sim {

// The fields every plan reports (planner-independent and planner-specific).
nlohmann::json plan_report_json(const PlanReport& r, double plan_ms);
// The dynamic window's terms as one plan computed them
// (docs/dynamic-iterations.md); null when the plan needed no window.
nlohmann::json complexity_terms_json(const ComplexityTerms& t);
// Smallest distance from the trajectory to a truth obstacle (m, capped at 10).
double min_truth_clearance(const TruthMap& truth, const Trajectory& t);
void write_trajectory_csv(const std::string& path, const Trajectory& t, double z_offset);
void write_json(const std::string& path, const nlohmann::json& doc);
// Closes `out` and throws InputError naming `path` if anything written to it
// was lost (a full disk, /dev/full). Every file output ends with it.
void finish_output(std::ofstream& out, const std::string& path);
// Map layers, raw / pruned / smoothed paths, start and goal.
void draw_plan(Svg& svg, const Svg::Frame& f, const TruthMap& truth, const GridMap& grid, const PlanOutput& out,
               const Vec3& start, const Vec3& goal);

}  // namespace dqp::sim
