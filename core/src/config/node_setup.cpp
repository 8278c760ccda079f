#include <dqp/config/node_setup.hpp>

#include <cmath>
#include <cstdio>

#include <dqp/capacity.hpp>

namespace dqp::node {

namespace {

// "X0,Y0,X1,Y1" -> the node's all-unknown map at the planner's resolution.
bool configure_map(const FixedText<160>& area, double resolution, const SafetyParams& safety, GridMap& map, char* why,
                   std::size_t n) {
  double v[4];
  char tail = 0;
  if (std::sscanf(area.c_str(), "%lf,%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &v[3], &tail) != 4 ||
      !std::isfinite(v[0] + v[1] + v[2] + v[3]) || !(v[2] > v[0]) || !(v[3] > v[1])) {
    std::snprintf(why, n, "--area '%s': expected XMIN,YMIN,XMAX,YMAX in metres with XMAX > XMIN, YMAX > YMIN", area.c_str());
    return false;
  }
  const double nx = std::ceil((v[2] - v[0]) / resolution - 1e-9), ny = std::ceil((v[3] - v[1]) / resolution - 1e-9);
  if (nx * ny > static_cast<double>(kMaxCells)) {
    std::snprintf(why, n,
                  "--area %s at %g m is %.0f x %.0f cells, over this board's capacity of %zu; use a coarser --resolution "
                  "or a smaller area",
                  area.c_str(), resolution, nx, ny, kMaxCells);
    return false;
  }
  GridGeometry g;
  g.nx = static_cast<int>(nx);
  g.ny = static_cast<int>(ny);
  g.resolution = resolution;
  g.origin = Vec3(v[0], v[1], 0.0);
  const Status st = map.configure(g, safety);
  if (st != Status::kOk) {
    std::snprintf(why, n, "--area: cannot build the map: %s", to_string(st));
    return false;
  }
  map.fill(CellState::kUnknown);
  map.update_layers();
  return true;
}

}  // namespace

bool prepare(const NodeSetupOptions& o, NodeStorage& storage, PlannerSet& planners, Planner*& planner, NodeParams& params,
             char* why, std::size_t n) {
  PlannerChoice choice;
  if (!choose_planner(o.planner, choice, why, n) || !flight_options_valid(o.flight, why, n)) return false;
  NodeSetupOptions copy = o;  // the declaration binds non-const fields; the checker only reads them
  RangeChecker check{why, n};
  declare_node_setup_options(check, copy);
  if (!check.ok) return false;
  if (o.area.empty()) {
    std::snprintf(why, n, "--area XMIN,YMIN,XMAX,YMAX is required (dqp-sim fly --node-args prints it for a world)");
    return false;
  }
  if (!configure_map(o.area, o.planner.resolution, planning_safety(choice, o.flight), storage.map, why, n)) return false;
  planners.q.params() = choice.q;
  planner = &planners.select(choice.spec);
  params = make_node_params(choice, o.flight, o.planner.seed);
  params.input_timeout_s = o.input_timeout_ms * 1e-3;
  params.scan_timeout_s = o.scan_timeout_ms * 1e-3;
  params.mission.charge_plan_time = false;  // real time: a plan takes the time it takes
  return true;
}

}  // namespace dqp::node
