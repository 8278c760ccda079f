#include <dqp/planners/planning.hpp>

#include <cstring>

namespace dqp {

namespace {

struct PlannerEntry {
  const char* name;      // exact name, or prefix before ":N"
  PlannerKind kind;
  bool takes_count;      // name:N with N >= 1
};

constexpr PlannerEntry kPlanners[] = {
    {"astar", PlannerKind::kAStar, false},
    {"astar4", PlannerKind::kAStar4, false},
    {"rrt", PlannerKind::kRrt, false},
    {"pso", PlannerKind::kPso, false},
    {"dynamic-q", PlannerKind::kDynamicQ, false},
    {"fixed-q", PlannerKind::kFixedQ, true},
};

bool parse_count(const char* s, int& out) {
  if (*s == '\0') return false;
  long v = 0;
  for (; *s; ++s) {
    if (*s < '0' || *s > '9') return false;
    v = v * 10 + (*s - '0');
    if (v > 1000000) return false;
  }
  if (v < 1) return false;
  out = static_cast<int>(v);
  return true;
}

Status check_endpoint(const GridMap& map, const Vec3& p, CellCoord& cell) {
  if (!map.world_to_cell(p, cell) || map.forbidden(map.index(cell))) return Status::kInvalidArgument;
  const double r = map.safety().robot_radius;
  if (map.point_clearance(p, r + map.resolution()) < r) return Status::kInvalidArgument;
  return Status::kOk;
}

}  // namespace

bool parse_planner(const char* text, PlannerSpec& out) {
  if (text == nullptr) return false;
  for (const PlannerEntry& e : kPlanners) {
    const std::size_t n = std::strlen(e.name);
    if (std::strncmp(text, e.name, n) != 0) continue;
    if (!e.takes_count && text[n] == '\0') {
      out = {e.kind, 0};
      return true;
    }
    if (e.takes_count && text[n] == ':' && parse_count(text + n + 1, out.episodes)) {
      out.kind = e.kind;
      return true;
    }
  }
  return false;
}

const char* planner_names() {
  // Built once from the table, so the list can never disagree with the parser.
  static char names[128] = {};
  if (names[0] == '\0') {
    std::size_t used = 0;
    for (const PlannerEntry& e : kPlanners) {
      const char* parts[3] = {used > 0 ? ", " : "", e.name, e.takes_count ? ":N" : ""};
      for (const char* part : parts)
        for (const char* ch = part; *ch && used + 1 < sizeof(names); ++ch) names[used++] = *ch;
    }
  }
  return names;
}

Planner& PlannerSet::select(const PlannerSpec& spec) {
  switch (spec.kind) {
    case PlannerKind::kAStar:
    case PlannerKind::kAStar4:
      astar.params().eight_connected = spec.kind == PlannerKind::kAStar;
      return astar;
    case PlannerKind::kRrt:
      return rrt;
    case PlannerKind::kPso:
      return pso;
    case PlannerKind::kFixedQ:
      q.params().policy = IterationPolicy::kFixed;
      q.params().fixed_episodes = spec.episodes;
      return q;
    case PlannerKind::kDynamicQ:
      break;
  }
  q.params().policy = IterationPolicy::kDynamic;
  return q;
}


std::size_t plan_static_bytes(const Planner& planner) {
  return planner.static_bytes() + sizeof(GridMap) + sizeof(PathRefiner) + sizeof(PlanOutput);
}

Status plan_path(Planner& planner, PathRefiner& refiner, const GridMap& map, const Vec3& start_in,
                 const Vec3& goal_in, std::uint64_t seed, const RefineParams& refine, PlanOutput& out,
                 const Deadline* deadline) {
  out.raw.clear();
  out.pruned.clear();
  out.trajectory.clear();
  PlanReport& report = out.report;
  report.clear();
  report.static_bytes = plan_static_bytes(planner);
  if (!map.layers_current()) return report.status = Status::kInvalidArgument;
  Vec3 start = start_in;
  Vec3 goal = goal_in;
  if (!map.is_3d()) start.z() = goal.z() = map.geometry().origin.z();
  CellCoord start_cell, goal_cell;
  if (check_endpoint(map, start, start_cell) != Status::kOk) return report.status = Status::kStartInvalid;
  if (check_endpoint(map, goal, goal_cell) != Status::kOk) return report.status = Status::kGoalInvalid;

  Rng rng(seed);
  const PlanInput input{map, start, goal, start_cell, goal_cell, deadline};
  if (start_cell == goal_cell) {
    // Nothing to search (and Q-learning could never "reach" the cell it
    // starts in): the straight line inside the cell, clear by check_endpoint.
    (void)out.raw.push_back(start);
    (void)out.raw.push_back(goal);
    report.status = Status::kOk;
  } else {
    report.status = planner.find_path(input, rng, out.raw, report);
  }
  if (report.status != Status::kOk) return report.status;
  report.status = refiner.refine(map, out.raw, refine, out.pruned, out.trajectory, report);
  return report.status;
}

}  // namespace dqp
