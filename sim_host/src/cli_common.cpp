#include "cli_common.hpp"

#include <sstream>

#include "error.hpp"

namespace dqp::sim {

void resolve_endpoints(const MapSource& src, const std::string& start_opt, const std::string& goal_opt, Vec3& start,
                       Vec3& goal) {
  auto pick = [&](const std::string& opt, const std::optional<Vec3>& fallback, const char* name) {
    if (!opt.empty()) return parse_point(opt, std::string("--") + name);
    if (fallback) return *fallback;
    throw InputError(std::string("--") + name + " is required: map '" + src.name + "' has no default " + name);
  };
  start = pick(start_opt, src.start, "start");
  goal = pick(goal_opt, src.goal, "goal");
  auto check = [&](const Vec3& p, const char* name) {
    if (!src.truth.inside(p.x(), p.y())) {
      std::ostringstream m;
      m << "--" << name << " (" << p.x() << "," << p.y() << ") is outside the map [" << src.truth.origin_x() << ", "
        << src.truth.origin_x() + src.truth.size_x() << "] x [" << src.truth.origin_y() << ", "
        << src.truth.origin_y() + src.truth.size_y() << "]";
      throw InputError(m.str());
    }
  };
  check(start, "start");
  check(goal, "goal");
}


}  // namespace dqp::sim
