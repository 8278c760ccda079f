#include <dqp/sim/cli_common.hpp>

#include <sys/utsname.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include <dqp/host/input_error.hpp>
#include <dqp/planners/planning.hpp>

namespace dqp::sim {

void resolve_endpoints(const MapSource& src, const std::string& start_opt, const std::string& goal_opt, Vec3& start,
                       Vec3& goal) {
  auto pick = [&](const std::string& opt, const std::optional<Vec3>& fallback, const char* name) {
    if (!opt.empty()) return host::parse_point(opt, std::string("--") + name);
    if (fallback) return *fallback;
    throw host::InputError(std::string("--") + name + " is required: map '" + src.name + "' has no default " + name);
  };
  start = pick(start_opt, src.start, "start");
  goal = pick(goal_opt, src.goal, "goal");
  auto check = [&](const Vec3& p, const char* name) {
    if (!src.truth.inside(p.x(), p.y())) {
      std::ostringstream m;
      m << "--" << name << " (" << p.x() << "," << p.y() << ") is outside the map [" << src.truth.origin_x() << ", "
        << src.truth.origin_x() + src.truth.size_x() << "] x [" << src.truth.origin_y() << ", "
        << src.truth.origin_y() + src.truth.size_y() << "]";
      throw host::InputError(m.str());
    }
  };
  check(start, "start");
  check(goal, "goal");
}

// When a plan found no path: whether the grid is the cause. A* at this
// resolution and at finer ones (down to 5 cm, within the board's cells):
// the first that connects start and goal names the resolution that opens
// the passage a coarse cell closes. Empty when the grid is not the cause.
std::string grid_hint(const MapSource& src, host::PlannerSetup& setup, const SafetyParams& safety, double resolution, const Vec3& start,
                      const Vec3& goal) {
  auto astar_finds = [&](double r) {
    if (src.truth.size_x() / r * (src.truth.size_y() / r) > static_cast<double>(kMaxCells)) return false;
    auto grid = std::make_unique<GridMap>();
    src.truth.to_grid(r, safety, *grid);
    auto out = std::make_unique<PlanOutput>();
    PlannerSpec spec;
    spec.kind = PlannerKind::kAStar;
    return plan_path(setup.set->select(spec), setup.set->refiner, *grid, start, goal, 1, setup.refine, *out) == Status::kOk;
  };
  if (astar_finds(resolution)) return "";  // the grid has a way: the planner missed it
  char hint[256];
  for (double r = resolution / 2; r >= 0.05 - 1e-9; r /= 2)
    if (astar_finds(r)) {
      std::snprintf(hint, sizeof hint,
                    "; at %g m cells no way keeps %.2f m from obstacles between start and goal (a passage closes at this "
                    "resolution): --resolution %g opens it",
                    resolution, safety.robot_radius, r);
      return hint;
    }
  std::snprintf(hint, sizeof hint,
                "; no way keeps %.2f m from obstacles between start and goal at any resolution down to 5 cm",
                safety.robot_radius);
  return hint;
}

namespace {
std::vector<std::string>& command_line_storage() {
  static std::vector<std::string> args;
  return args;
}
}  // namespace

void set_command_line(int argc, char** argv) { command_line_storage().assign(argv, argv + argc); }
const std::vector<std::string>& command_line() { return command_line_storage(); }

nlohmann::json machine_description() {
  nlohmann::json m;
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) == 0) m["host"] = host;
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);)
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) {
      m["cpu"] = line.substr(line.find(':') + 2);
      break;
    }
  m["cores"] = ::sysconf(_SC_NPROCESSORS_ONLN);
  struct utsname u {};
  if (::uname(&u) == 0) m["kernel"] = std::string(u.sysname) + " " + u.release + " " + u.machine;
  return m;
}

}  // namespace dqp::sim
