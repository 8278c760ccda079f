// dqp-sim plan: one plan on a fully known map.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <vector>

#include <dqp/sim/cli_common.hpp>
#include <dqp/planners/complexity.hpp>
#include <dqp/sim/commands.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/sim/outputs.hpp>
#include <dqp/sim/run_result.hpp>
#include <dqp/sim/sim_planners.hpp>

namespace dqp::sim {

namespace {

// Iteration efficiency of a Q-learning plan that trained `used` episodes:
// used / the fewest episodes after which the greedy path is, and stays,
// collision-free (against the truth) and within 5 % of its final length.
// Found by checkpointed training on the same seed: training is the same
// whatever the episode budget (only the stopping rule differs), so a cold
// fixed-q:k plan is the dynamic plan's training stopped after k episodes.
// Checkpoints every ceil(used / 200) episodes (the answer is that exact) and
// at `used`; greedy rollouts only (no best-episode fallback).
EfficiencySample iteration_efficiency(const PlanArgs& a, const MapSource& src, const GridMap& grid, const Vec3& start,
                                      const Vec3& goal, const host::PlannerSetup& setup, int used) {
  constexpr double kWithin = 1.05;
  constexpr int kCheckpoints = 200;
  EfficiencySample e;
  e.measured = true;
  e.episodes = used;
  if (used <= 0) return e;
  host::PlannerSetup probe;
  configure_sim_planners(a.planner, probe);
  QParams& q = probe.set->q.params();
  q = setup.set->q.params();  // select() below makes it fixed-q:k
  q.warm_start = false;  // every checkpoint trains from scratch, as the plan did
  q.best_episode_fallback = false;
  PlannerSpec fixed{PlannerKind::kFixedQ, 0};
  auto out = std::make_unique<PlanOutput>();
  const int stride = (used + kCheckpoints - 1) / kCheckpoints;
  std::vector<std::pair<int, double>> lengths;  // checkpoint, path length (< 0: none or colliding)
  for (int k = stride; ; k = std::min(k + stride, used)) {
    fixed.episodes = k;
    Planner& planner = probe.set->select(fixed);
    const Status st = plan_path(planner, probe.set->refiner, grid, start, goal, a.planner.seed, probe.refine, *out);
    const bool clear = st == Status::kOk && min_truth_clearance(src.truth, out->trajectory) >= probe.safety.robot_radius - 1e-9;
    lengths.emplace_back(k, clear ? out->report.path_length_m : -1.0);
    if (k == used) break;
  }
  const double final_length = lengths.back().second;
  if (final_length < 0) return e;  // no greedy path after all the episodes: the plan was its best episode
  e.greedy_path = true;
  e.enough = used;
  for (auto it = lengths.rbegin(); it != lengths.rend(); ++it) {
    if (it->second < 0 || it->second > final_length * kWithin) break;
    e.enough = it->first;
  }
  e.checkpoint_stride = stride;
  return e;
}

// The report's face of the efficiency (docs/dynamic-iterations.md).
nlohmann::json efficiency_json(const EfficiencySample& e) {
  nlohmann::json j = {{"episodes", e.episodes}};
  if (e.episodes <= 0) return j;
  if (!e.greedy_path) {
    j["enough"] = nullptr;
    return j;
  }
  j["enough"] = e.enough;
  j["checkpoint_stride"] = e.checkpoint_stride;
  j["ratio"] = e.ratio();
  return j;
}

// Bad input the plan found: endpoints in an obstacle, a path longer than the
// board holds.
void refuse_plan_status(const PlanArgs& a, Status st) {
  if (st == Status::kStartInvalid || st == Status::kGoalInvalid) throw host::InputError(to_string(st));
  if (st != Status::kCapacityExceeded) return;
  char why[256];
  std::snprintf(why, sizeof why,
                "the path needs more than the %zu waypoints this board holds (max_path): plan at a coarser --resolution "
                "than %g m, or with a nearer --goal",
                kMaxPath, a.planner.resolution);
  throw host::InputError(why);
}

// What the plan was asked, with which options, and what it found.
nlohmann::json plan_report(const PlanArgs& a, host::PlannerSetup& setup, const PlanOutput& out, double plan_ms,
                           const Vec3& start, const Vec3& goal) {
  nlohmann::json report = plan_report_json(out.report, plan_ms);
  report["world"] = a.world;
  report["planner"] = a.planner.planner.c_str();
  report["resolution"] = a.planner.resolution;
  report["seed"] = a.planner.seed;
  report["start"] = {start.x(), start.y()};
  report["goal"] = {goal.x(), goal.y()};
  const QParams& q = setup.set->q.params();
  report["q_init"] = q.init == QInit::kPotential ? "potential" : "uniform";
  report["warm_start"] = q.warm_start;
  report["backward_replay"] = q.backward_replay;
  report["moves"] = q.diagonal_moves ? 8 : 4;
  // The window's terms (docs/dynamic-iterations.md), as the planner computed them.
  if (setup.spec.kind == PlannerKind::kDynamicQ && !setup.external) {
    if (nlohmann::json terms = complexity_terms_json(out.report.complexity); !terms.is_null())
      report["complexity_terms"] = std::move(terms);
  }
  report["risk_discount"] = q.risk_discount;
  report["refinement"] = {{"prune_margin_m", setup.refine.prune_margin_m},
                          {"max_knot_spacing_m", setup.refine.max_knot_spacing_m},
                          {"tighten_rounds", setup.refine.tighten_rounds},
                          {"spline_repair_rounds", setup.refine.spline_repair_rounds},
                          {"spline", setup.refine.smooth}};
  return report;
}

void draw_plan_picture(const PlanArgs& a, const TruthMap& truth, const GridMap& grid, const PlanOutput& out,
                       double plan_ms, const Vec3& start, const Vec3& goal) {
  const double scale = std::clamp(800.0 / std::max(truth.size_x(), truth.size_y()), 1.0, 40.0);
  Svg svg(std::max(truth.size_x() * scale + 65, 700.0), truth.size_y() * scale + 170);
  const Svg::Frame f{55, 24, scale, truth.origin_x(), truth.origin_y(), truth.size_y()};
  draw_plan(svg, f, truth, grid, out, start, goal);
  svg.axes(f, truth.size_x(), truth.size_y());
  const double ly = truth.size_y() * scale + 78;
  svg.legend(10, ly, {{"#303030", "occupied cell"}, {"#f2a0a0", "inflation (robot radius)"}, {"#fbe3a0", "risk zone"},
                      {"#d8d8e8", "unknown (the map does not say)"}});
  svg.legend(230, ly, {{"#888888", "raw grid path"}, {"#1f5fd0", "pruned path"}, {"#119944", "cubic spline trajectory"}});
  char caption[256];
  std::snprintf(caption, sizeof caption, "%s  %s  %.2f m  %.1f ms  episodes %d  W %d", a.world.c_str(),
                a.planner.planner.c_str(), out.report.path_length_m, plan_ms, out.report.episodes, out.report.window);
  svg.text(10, 16, caption, 12);
  svg.write(a.svg);
}

// The one-line summary on stdout, or why the plan failed on stderr.
void print_plan_outcome(const PlanArgs& a, Status st, const PlanOutput& out, double plan_ms, double clearance,
                        bool collision, const MapSource& src, host::PlannerSetup& setup, const Vec3& start,
                        const Vec3& goal) {
  if (st == Status::kOk)
    std::printf("%s: path %.2f m (raw %.2f, pruned %.2f), %.1f ms, episodes %d, W %d, min clearance %.2f m\n",
                a.planner.planner.c_str(), out.report.path_length_m, out.report.raw_length_m,
                out.report.pruned_length_m, plan_ms, out.report.episodes, out.report.window, clearance);
  if (st == Status::kOk && !collision) return;
  // A path closer to the truth than the robot radius is never a success
  // (the planning grid hides something the truth has, e.g. unknown pixels).
  if (collision)
    std::fprintf(stderr, "dqp-sim plan: the path comes within %.2f m of an obstacle, less than the robot radius %.2f m\n",
                 clearance, setup.safety.robot_radius);
  else
    std::fprintf(stderr, "dqp-sim plan: no path: %s%s\n", to_string(st),
                 st == Status::kNoPath ? grid_hint(src, setup, setup.safety, a.planner.resolution, start, goal).c_str() : "");
}

}  // namespace

int run_plan(const PlanArgs& a, nlohmann::json& report, RunResult& result, bool print) {
  host::check_output_files({{"--report", a.report_json}, {"--path", a.path_csv}, {"--svg", a.svg}}, {a.world});
  const MapSource src = load_map_source(a.world);
  Vec3 start, goal;
  resolve_endpoints(src, a.start, a.goal, start, goal);
  host::PlannerSetup setup;
  configure_sim_planners(a.planner, setup);
  if (a.efficiency && (setup.external || !is_q_learning(setup.spec.kind)))
    throw host::InputError("--efficiency measures Q-learning's episodes: give --planner dynamic-q or fixed-q:N");
  auto grid = std::make_unique<GridMap>();
  src.truth.to_grid(a.planner.resolution, setup.safety, *grid);
  auto out = std::make_unique<PlanOutput>();

  const auto t0 = std::chrono::steady_clock::now();
  const Status st = plan_path(setup.planner(), setup.set->refiner, *grid, start, goal, a.planner.seed, setup.refine, *out);
  const double plan_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  refuse_plan_status(a, st);
  report = plan_report(a, setup, *out, plan_ms, start, goal);
  const bool ok = st == Status::kOk;
  result = RunResult{};
  result.planned = true;
  result.plan_ms_mean = result.plan_ms_max = plan_ms;
  result.plans = {{plan_ms, out->report.episodes}};
  result.static_bytes = static_cast<double>(out->report.static_bytes);
  result.from_best_episode = out->report.from_best_episode;
  result.length_m = out->report.path_length_m;
  if (a.efficiency && ok) {
    result.efficiency = iteration_efficiency(a, src, *grid, start, goal, setup, out->report.episodes);
    report["iteration_efficiency"] = efficiency_json(result.efficiency);
  }
  bool collision = false;
  if (ok) {
    result.min_clearance_m = min_truth_clearance(src.truth, out->trajectory);
    report["min_clearance_m"] = result.min_clearance_m;
    collision = result.min_clearance_m < setup.safety.robot_radius - 1e-9;
    report["collision_free"] = !collision;
    report["samples"] = out->trajectory.size();
  }
  if (!a.report_json.empty()) write_json(a.report_json, report);
  if (ok && !a.path_csv.empty()) write_trajectory_csv(a.path_csv, out->trajectory, 0.0);
  if (!a.svg.empty()) draw_plan_picture(a, src.truth, *grid, *out, plan_ms, start, goal);
  result.exit_code = ok && !collision ? 0 : 1;
  if (print) print_plan_outcome(a, st, *out, plan_ms, result.min_clearance_m, collision, src, setup, start, goal);
  return result.exit_code;
}

void register_plan(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd = app.add_subcommand("plan", "plan once on a fully known map");
  cmd->footer(kClearanceAndDeterminismHelp);
  cmd->add_option("--world", args->world, "indoor, outdoor, or a map file (*.yaml, *.map, *.json)")->capture_default_str();
  cmd->add_option("--start", args->start, "start X,Y[,Z] in m (default: the world's)");
  cmd->add_option("--goal", args->goal, "goal X,Y[,Z] in m (default: the world's)");
  add_sim_planner_options(*cmd, args->planner);
  cmd->add_option("--path", args->path_csv, "write the smoothed trajectory (CSV x,y,z)");
  cmd->add_option("--report", args->report_json, "write the plan report (JSON)");
  cmd->add_option("--svg", args->svg, "write a picture of the plan (SVG)");
  cmd->add_flag("--efficiency", args->efficiency,
                "Q-learning: retrain with checkpoints and report the iteration efficiency (episodes used / enough)");
  cmd->callback([args, &exit_code]() {
    nlohmann::json report;
    RunResult result;
    exit_code = run_plan(*args, report, result, true);
  });
}

}  // namespace dqp::sim
