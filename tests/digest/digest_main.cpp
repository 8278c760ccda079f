// Prints one line per plan on seeded random maps: status, episodes, window and
// an FNV-1a hash of the trajectory's positions. The cross-architecture test
// runs this on x86_64 and on aarch64 (qemu-user) and requires equal output;
// the timing budget runs it for one planner under qemu's instruction counter
// on both instruction sets (tests/budget: the aarch64/x86_64 factor).
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>

#include <dqp/planners/planning.hpp>

namespace {

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

}  // namespace

int main(int argc, char** argv) {
  int maps = 6;
  const char* only = argc > 2 ? argv[2] : nullptr;
  dqp::PlannerSpec only_spec;
  if (argc > 3 || (argc > 1 && (std::strcmp(argv[1], "--help") == 0 || std::sscanf(argv[1], "%d", &maps) != 1 || maps < 1)) ||
      (only != nullptr && !dqp::parse_planner(only, only_spec))) {
    std::printf("usage: dqp-digest [MAPS [PLANNER]]\n  plans on MAPS seeded random maps (default 6) with every planner, or "
                "only PLANNER, and prints a digest line per plan\n");
    return argc > 1 && std::strcmp(argv[1], "--help") == 0 ? 0 : 2;
  }
  auto map = std::make_unique<dqp::GridMap>();
  auto planners = std::make_unique<dqp::PlannerSet>();
  auto out = std::make_unique<dqp::PlanOutput>();
  const char* names[] = {"dynamic-q", "fixed-q:200", "astar", "astar4", "rrt", "pso"};
  for (int m = 0; m < maps; ++m) {
    dqp::Rng rng(1000 + m);
    dqp::GridGeometry g;
    g.nx = 24 + static_cast<int>(rng.below(16));
    g.ny = 24 + static_cast<int>(rng.below(16));
    g.resolution = m % 2 == 0 ? 1.0 : 0.5;
    if (map->configure(g, {}) != dqp::Status::kOk) {
      std::fprintf(stderr, "dqp-digest: map %d does not configure\n", m);
      return 1;
    }
    map->fill(dqp::CellState::kFree);
    for (int b = 0; b < 30; ++b) {
      const int x0 = static_cast<int>(rng.below(g.nx)), y0 = static_cast<int>(rng.below(g.ny));
      const int w = 1 + static_cast<int>(rng.below(5)), h = 1 + static_cast<int>(rng.below(5));
      for (int y = y0; y < y0 + h; ++y)
        for (int x = x0; x < x0 + w; ++x)
          if (!(x < 4 && y < 4) && !(x >= g.nx - 4 && y >= g.ny - 4)) map->set_state({x, y, 0}, dqp::CellState::kOccupied);
    }
    map->update_layers();
    const dqp::Vec3 start = map->cell_center(dqp::CellCoord{1, 1, 0});
    const dqp::Vec3 goal = map->cell_center(dqp::CellCoord{g.nx - 2, g.ny - 2, 0});
    for (const char* name : names) {
      if (only != nullptr && std::strcmp(name, only) != 0) continue;
      const bool is_q = std::strstr(name, "-q") != nullptr;
      for (int paper = 0; paper < (is_q ? 2 : 1); ++paper) {
        dqp::PlannerSpec spec;
        if (!dqp::parse_planner(name, spec)) {
          std::fprintf(stderr, "dqp-digest: unknown planner %s\n", name);
          return 2;
        }
        planners->q.params() = paper ? dqp::QParams::paper() : dqp::QParams::recommended();
        planners->q.reset();
        // Small caps: this also runs under qemu-user, about 50x slower.
        planners->q.params().max_episodes = 1500;
        planners->q.params().max_steps_per_episode = 20000;
        dqp::Planner& planner = planners->select(spec);
        const dqp::Status st = dqp::plan_path(planner, planners->refiner, *map, start, goal, 7 + m, {}, *out);
        std::uint64_t h = 1469598103934665603ULL;
        for (const auto& s : out->trajectory) h = fnv1a(s.position.data(), sizeof(double) * 3, h);
        std::printf("map %d %-12s %-11s status=%d episodes=%d window=%d samples=%zu hash=%016llx\n", m, name,
                    paper ? "paper" : "recommended", static_cast<int>(st), out->report.episodes, out->report.window,
                    out->trajectory.size(), static_cast<unsigned long long>(h));
      }
    }
  }
  return 0;
}
