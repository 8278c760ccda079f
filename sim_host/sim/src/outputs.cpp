#include <dqp/sim/outputs.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iomanip>

#include <dqp/host/input_error.hpp>

namespace dqp::sim {

nlohmann::json plan_report_json(const PlanReport& r, double plan_ms) {
  nlohmann::json j;
  j["ok"] = r.ok();
  j["status"] = to_string(r.status);
  j["path_length_m"] = r.path_length_m;
  j["raw_length_m"] = r.raw_length_m;
  j["pruned_length_m"] = r.pruned_length_m;
  j["unknown_length_m"] = r.unknown_length_m;
  j["spline_fallback_segments"] = r.spline_fallback_segments;
  j["plan_ms"] = plan_ms;
  j["episodes"] = r.episodes;
  j["window"] = r.window;
  j["converged"] = r.converged;
  j["step_cap"] = r.step_cap;
  j["abandoned"] = r.abandoned;
  j["training_steps"] = r.training_steps;
  j["q_updates"] = r.q_updates;
  j["repeated_steps"] = r.repeated_steps;
  j["deadline_cut"] = r.deadline_cut;
  j["complexity"] = r.complexity.complexity;
  j["from_best_episode"] = r.from_best_episode;
  j["rewards"] = std::vector<float>(r.rewards.begin(), r.rewards.end());
  j["expanded_nodes"] = r.expanded_nodes;
  j["tree_size"] = r.tree_size;
  j["iterations"] = r.iterations;
  j["static_bytes"] = r.static_bytes;
  return j;
}

nlohmann::json complexity_terms_json(const ComplexityTerms& t) {
  // grid_size is set only by compute_complexity: a plan with start and goal
  // in one cell, or a goal out of reach, computed no window.
  if (!(t.grid_size > 0)) return nullptr;
  return {{"obstacles", t.num_obstacles}, {"occupied_cells", t.occupied_cells},
          {"environment_size", t.environment_size},
          {"density", t.density}, {"goal_distance_m", t.goal_distance},
          {"avg_distance_expected_m", t.avg_distance_expected},
          {"avg_distance_current_m", t.avg_distance_current},
          {"spacing_measured", t.spacing_measured}, {"sdf", t.sdf}, {"max_sdf", t.max_sdf},
          {"complexity", t.complexity}, {"window_scale", t.window_scale},
          {"window_min", t.window_min}, {"window_max", t.window_max}};
}

double min_truth_clearance(const TruthMap& truth, const Trajectory& t) {
  double m = 10.0;
  for (const TrajectorySample& s : t) m = std::min(m, truth.clearance(s.position.x(), s.position.y(), 10.0));
  return m;
}

void finish_output(std::ofstream& out, const std::string& path) {
  // Buffered data reaches the file at close: only then is a full disk
  // (/dev/full) or a lost device known.
  errno = 0;
  out.close();
  if (out.fail())
    throw host::InputError(path + ": write failed" + (errno != 0 ? std::string(" (") + std::strerror(errno) + ")" : std::string()));
}

void write_trajectory_csv(const std::string& path, const Trajectory& t, double z_offset) {
  std::ofstream out(path);
  if (!out) throw host::InputError(path + ": cannot write file");
  out << "x,y,z\n" << std::fixed << std::setprecision(4);
  for (const TrajectorySample& s : t) out << s.position.x() << "," << s.position.y() << "," << s.position.z() + z_offset << "\n";
  finish_output(out, path);
}


void write_json(const std::string& path, const nlohmann::json& doc) {
  std::ofstream out(path);
  if (!out) throw host::InputError(path + ": cannot write file");
  out << doc.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  finish_output(out, path);
}

void draw_plan(Svg& svg, const Svg::Frame& f, const TruthMap& truth, const GridMap& grid, const PlanOutput& out,
               const Vec3& start, const Vec3& goal) {
  svg.grid_layers(f, grid);
  svg.truth_layer(f, truth, "#000000");
  svg.polyline(f, to_points(out.raw), "#888888", 1.5, "stroke-dasharray=\"4,3\"");
  svg.polyline(f, to_points(out.pruned), "#1f5fd0", 1.5);
  std::vector<Vec3> traj;
  for (const TrajectorySample& s : out.trajectory) traj.push_back(s.position);
  svg.polyline(f, traj, "#119944", 3.0);
  svg.circle(f, start, 6, "#119944");
  svg.cross(f, goal, 7, "#d01010");
}

}  // namespace dqp::sim
