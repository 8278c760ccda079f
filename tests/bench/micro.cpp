// Microbenchmarks of the core's inner loops (Google Benchmark), on the paper's
// worlds as the simulator rasterises them. `./dqp bench --micro` runs them;
// each prints its rate as a counter (per second of CPU time on one core):
//   q_training_steps   Q-learning training steps, one TD update each (the
//                      recommended mode's episode replay and sweeps on top);
//                      not the steps of repeated episodes (repeated_steps)
//   q_updates          Q-values computed: training steps, replayed steps and
//                      sweep backups (paper mode: the training steps alone)
//   astar_expansions   A* node expansions
//   segment_checks     exact segment-versus-sub-cell clearance checks
//   refine_paths       line-of-sight pruning + cubic spline of one grid path
//   cold_plans         whole dynamic-q plans (training from an untrained
//                      table, greedy path, refinement), as plan_path runs them
//   scans              360-beam LIDAR scans integrated into the map (rays,
//                      obstacle sub-cells, safety layers where they changed)
//   layer_updates      a 3D map's safety layers (clearance, flags, moves)
//                      worked out for every cell
// Timings are never asserted: machines here are noisy; the budgets that fail
// CI are instruction counts (docs/budgets.md).
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <string>

#include <dqp/planners/planning.hpp>
#include <dqp/rng.hpp>
#include <dqp/map/scan.hpp>
#include <dqp/sim/world.hpp>

namespace dqp {
namespace {

struct World {
  sim::MapSource source;
  std::unique_ptr<GridMap> map = std::make_unique<GridMap>();
  Vec3 start, goal;
};

// The world rasterised at `resolution` (robot radius 0.4 m, risk zone 1 m), built once per (world, resolution).
const World& world(const std::string& name, double resolution) {
  static std::unique_ptr<World> cache[2][3];
  const int w = name == "indoor" ? 0 : 1;
  const int r = resolution >= 1.0 ? 0 : resolution >= 0.5 ? 1 : 2;
  if (!cache[w][r]) {
    auto built = std::make_unique<World>();
    built->source = sim::load_map_source(name);
    SafetyParams safety;
    safety.robot_radius = 0.4;
    safety.risk_zone = 1.0;
    built->source.truth.to_grid(resolution, safety, *built->map);
    built->start = *built->source.start;
    built->goal = *built->source.goal;
    cache[w][r] = std::move(built);
  }
  return *cache[w][r];
}

PlanInput input_for(const World& w, CellCoord& s, CellCoord& g) {
  (void)w.map->world_to_cell(w.start, s);
  (void)w.map->world_to_cell(w.goal, g);
  return PlanInput{*w.map, w.start, w.goal, s, g, nullptr};
}

// Cold plans (no warm start), 300 fixed episodes: the rate of training steps.
void q_training(benchmark::State& state, const char* name, double resolution, bool paper) {
  const World& w = world(name, resolution);
  auto planner = std::make_unique<QPlanner>();
  planner->params() = paper ? QParams::paper() : QParams::recommended();
  planner->params().warm_start = false;
  planner->params().policy = IterationPolicy::kFixed;
  planner->params().fixed_episodes = 300;
  auto out = std::make_unique<PlanOutput>();
  CellCoord s, g;
  const PlanInput in = input_for(w, s, g);
  long long steps = 0, updates = 0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    Rng rng(seed++);
    out->report.clear();
    benchmark::DoNotOptimize(planner->find_path(in, rng, out->raw, out->report));
    steps += out->report.training_steps - out->report.repeated_steps;
    updates += out->report.q_updates;
  }
  state.counters["q_training_steps"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["q_updates"] = benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(q_training, indoor_1m_recommended, "indoor", 1.0, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(q_training, indoor_1m_paper, "indoor", 1.0, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(q_training, outdoor_05m_recommended, "outdoor", 0.5, false)->Unit(benchmark::kMillisecond);

void astar(benchmark::State& state, const char* name, double resolution) {
  const World& w = world(name, resolution);
  auto planner = std::make_unique<AStarPlanner>();
  auto out = std::make_unique<PlanOutput>();
  CellCoord s, g;
  const PlanInput in = input_for(w, s, g);
  long long expanded = 0;
  Rng rng(1);
  for (auto _ : state) {
    out->report.clear();
    benchmark::DoNotOptimize(planner->find_path(in, rng, out->raw, out->report));
    expanded += out->report.expanded_nodes;
  }
  state.counters["astar_expansions"] = benchmark::Counter(static_cast<double>(expanded), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(astar, indoor_05m, "indoor", 0.5)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(astar, outdoor_025m, "outdoor", 0.25)->Unit(benchmark::kMicrosecond);

// Random segments of 0.5-5 m in the world, at the robot radius.
void segment_checks(benchmark::State& state, const char* name, double resolution) {
  const World& w = world(name, resolution);
  const GridGeometry& geo = w.map->geometry();
  constexpr int kSegments = 4096;
  auto a = std::make_unique<Vec3[]>(kSegments), b = std::make_unique<Vec3[]>(kSegments);
  Rng rng(7);
  for (int i = 0; i < kSegments; ++i) {
    const double x = geo.origin.x() + rng.uniform() * geo.nx * geo.resolution;
    const double y = geo.origin.y() + rng.uniform() * geo.ny * geo.resolution;
    const double len = 0.5 + 4.5 * rng.uniform(), ang = 2 * M_PI * rng.uniform();
    a[i] = Vec3(x, y, 0);
    b[i] = Vec3(x + len * std::cos(ang), y + len * std::sin(ang), 0);
  }
  long long checks = 0;
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(w.map->segment_clear(a[i], b[i], 0.4));
    i = (i + 1) % kSegments;
    ++checks;
  }
  state.counters["segment_checks"] = benchmark::Counter(static_cast<double>(checks), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(segment_checks, indoor_05m, "indoor", 0.5);
BENCHMARK_CAPTURE(segment_checks, outdoor_05m, "outdoor", 0.5);

// A whole cold plan with dynamic iterations (no warm start): the issue's
// "cold plan of the known map". Unlike `dqp-sim plan` in a fresh process, the
// planner's storage is already paged in (as on the vehicle after start-up).
void cold_plan(benchmark::State& state, const char* name, double resolution) {
  const World& w = world(name, resolution);
  auto planners = std::make_unique<PlannerSet>();
  auto out = std::make_unique<PlanOutput>();
  planners->q.params() = QParams::recommended();
  planners->q.params().warm_start = false;
  Planner& planner = planners->select(PlannerSpec{PlannerKind::kDynamicQ, 0});
  const RefineParams refine;
  long long plans = 0, episodes = 0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    if (plan_path(planner, planners->refiner, *w.map, w.start, w.goal, seed++, refine, *out) != Status::kOk) {
      state.SkipWithError("no plan");
      return;
    }
    ++plans;
    episodes += out->report.episodes;
  }
  state.counters["cold_plans"] = benchmark::Counter(static_cast<double>(plans), benchmark::Counter::kIsRate);
  state.counters["episodes"] = static_cast<double>(episodes) / static_cast<double>(plans);
}
BENCHMARK_CAPTURE(cold_plan, indoor_1m, "indoor", 1.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(cold_plan, outdoor_1m, "outdoor", 1.0)->Unit(benchmark::kMillisecond);

// Pruning and spline of A*'s grid path.
void refine(benchmark::State& state, const char* name, double resolution) {
  const World& w = world(name, resolution);
  auto planners = std::make_unique<PlannerSet>();
  auto out = std::make_unique<PlanOutput>();
  CellCoord s, g;
  const PlanInput in = input_for(w, s, g);
  Rng rng(1);
  if (planners->astar.find_path(in, rng, out->raw, out->report) != Status::kOk) {
    state.SkipWithError("A* found no path to refine");
    return;
  }
  const RefineParams params;
  long long paths = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(planners->refiner.refine(*w.map, out->raw, params, out->pruned, out->trajectory, out->report));
    ++paths;
  }
  state.counters["refine_paths"] = benchmark::Counter(static_cast<double>(paths), benchmark::Counter::kIsRate);
  state.counters["raw_points"] = static_cast<double>(out->raw.size());
}
BENCHMARK_CAPTURE(refine, indoor_05m, "indoor", 0.5)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(refine, outdoor_05m, "outdoor", 0.5)->Unit(benchmark::kMicrosecond);

// A 360-beam, 10 m scan from the start, into a map that knows nothing: each
// iteration starts from the unknown map (copied outside the timing).
void scan_update(benchmark::State& state, const char* name, double resolution) {
  const World& w = world(name, resolution);
  auto scan = std::make_unique<Scan>();
  scan->origin = w.start;
  scan->range_max = 10.0;
  scan->beams = 360;
  scan->angle_min = -M_PI;
  scan->angle_increment = 2 * M_PI / 360;
  for (int i = 0; i < scan->beams; ++i)
    scan->ranges[i] = static_cast<float>(
        w.source.truth.raycast(w.start.x(), w.start.y(), scan->angle_min + i * scan->angle_increment, scan->range_max));
  auto unknown = std::make_unique<GridMap>(*w.map);
  unknown->fill(CellState::kUnknown);
  unknown->update_layers();
  auto map = std::make_unique<GridMap>();
  long long scans = 0;
  for (auto _ : state) {
    state.PauseTiming();
    *map = *unknown;
    state.ResumeTiming();
    benchmark::DoNotOptimize(integrate_scan(*map, *scan));
    ++scans;
  }
  state.counters["scans"] = benchmark::Counter(static_cast<double>(scans), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(scan_update, indoor_05m, "indoor", 0.5)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(scan_update, outdoor_05m, "outdoor", 0.5)->Unit(benchmark::kMicrosecond);

// A 40 x 40 x 10 m room at 0.5 m (128,000 cells): walls to the ceiling, a
// table, pillars; every cell's layers from scratch (update_layers), robot
// radius 0.4 m, risk zone 1 m.
void layers_3d(benchmark::State& state) {
  GridGeometry g;
  g.nx = 80;
  g.ny = 80;
  g.nz = 20;
  g.resolution = 0.5;
  SafetyParams safety;
  safety.robot_radius = 0.4;
  safety.risk_zone = 1.0;
  auto fresh = std::make_unique<GridMap>();
  if (fresh->configure(g, safety) != Status::kOk) {
    state.SkipWithError("configure");
    return;
  }
  auto box = [&](int x0, int y0, int z0, int x1, int y1, int z1) {
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) fresh->set_state({x, y, z}, CellState::kOccupied);
  };
  box(0, 0, 0, 79, 0, 19);     // the walls
  box(0, 79, 0, 79, 79, 19);
  box(0, 0, 0, 0, 79, 19);
  box(79, 0, 0, 79, 79, 19);
  box(30, 10, 0, 31, 60, 19);  // a wall with a door ...
  box(30, 34, 0, 31, 40, 4);   // ... under a lintel above 2.5 m
  box(50, 50, 3, 60, 60, 3);   // a table top at 1.5 m
  for (int k = 0; k < 8; ++k) box(10 + 8 * k, 70, 0, 11 + 8 * k, 71, 19);  // pillars
  auto map = std::make_unique<GridMap>();
  long long updates = 0;
  for (auto _ : state) {
    state.PauseTiming();
    *map = *fresh;  // every cell stale
    state.ResumeTiming();
    map->update_layers();
    benchmark::DoNotOptimize(map->clearance(0));
    ++updates;
  }
  state.counters["layer_updates"] = benchmark::Counter(static_cast<double>(updates), benchmark::Counter::kIsRate);
}
BENCHMARK(layers_3d)->Name("layers_3d/room_40x40x10m_05m")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace dqp

BENCHMARK_MAIN();
