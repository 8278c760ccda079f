#include "cli_common.hpp"

#include <cmath>
#include <sstream>

#include "error.hpp"

namespace dqp::sim {

Vec3 parse_point(const std::string& text, const std::string& option) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    std::size_t used = 0;
    double d = 0;
    try {
      d = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != part.size() || !std::isfinite(d))
      throw InputError(option + " '" + text + "': expected X,Y or X,Y,Z in metres");
    v.push_back(d);
  }
  if (!text.empty() && text.back() == ',') v.clear();
  if (v.size() != 2 && v.size() != 3) throw InputError(option + " '" + text + "': expected X,Y or X,Y,Z in metres");
  return {v[0], v[1], v.size() == 3 ? v[2] : 0.0};
}

void add_planner_options(CLI::App& cmd, PlannerOptions& o) {
  cmd.add_option("--planner", o.planner, std::string("planner: ") + planner_names())->capture_default_str();
  cmd.add_option("--resolution", o.resolution, "planning grid cell size, m")->capture_default_str();
  cmd.add_option("--seed", o.seed, "random seed (same seed, same result)")->capture_default_str();
  cmd.add_option("--robot-radius", o.robot_radius, "inflation radius, m")->capture_default_str();
  cmd.add_option("--risk-zone", o.risk_zone, "risk zone around obstacles, m (penalised, not forbidden)")->capture_default_str();
  cmd.add_option("--risk-weight", o.risk_weight, "extra cost per metre inside the risk zone")->capture_default_str();
  cmd.add_flag("--paper", o.paper, "Q-learning exactly as the paper (4 moves, uniform init, no warm start, no replay)");
  cmd.add_option("--q-init", o.q_init, "Q-table initialisation: uniform (paper) or potential (default)");
  cmd.add_option("--warm-start", o.warm_start, "replans reuse the Q-table: on (default) or off");
  cmd.add_option("--replay", o.replay, "replay each Q episode backwards: on (default) or off");
  cmd.add_option("--moves", o.moves, "Q-learning moves in 2D: 4 (paper) or 8 (default, with diagonals)");
  cmd.add_option("--max-episodes", o.max_episodes, "hard cap on Q-learning episodes per plan")->capture_default_str();
}

Planner& PlannerSetup::planner() { return set->select(spec); }

void configure_planners(const PlannerOptions& o, PlannerSetup& setup) {
  if (!parse_planner(o.planner.c_str(), setup.spec))
    throw InputError("--planner '" + o.planner + "': unknown planner; valid: " + planner_names());
  if (!(o.resolution > 0) || !std::isfinite(o.resolution)) throw InputError("--resolution must be a positive number of metres");
  if (!(o.robot_radius >= 0) || !std::isfinite(o.robot_radius)) throw InputError("--robot-radius must be >= 0");
  if (!(o.risk_zone >= 0) || !std::isfinite(o.risk_zone)) throw InputError("--risk-zone must be >= 0");
  if (!(o.risk_weight >= 0) || !std::isfinite(o.risk_weight)) throw InputError("--risk-weight must be >= 0");
  if (o.max_episodes < 1 || o.max_episodes > static_cast<int>(kMaxEpisodes))
    throw InputError("--max-episodes must be 1.." + std::to_string(kMaxEpisodes));
  QParams q = o.paper ? QParams::paper() : QParams::recommended();
  auto on_off = [](const std::string& v, const char* option, bool& out) {
    if (v.empty()) return;
    if (v != "on" && v != "off") throw InputError(std::string(option) + " '" + v + "': expected on or off");
    out = v == "on";
  };
  if (!o.q_init.empty()) {
    if (o.q_init != "uniform" && o.q_init != "potential")
      throw InputError("--q-init '" + o.q_init + "': expected uniform or potential");
    q.init = o.q_init == "uniform" ? QInit::kUniform : QInit::kPotential;
  }
  on_off(o.warm_start, "--warm-start", q.warm_start);
  on_off(o.replay, "--replay", q.backward_replay);
  if (o.moves != 0) {
    if (o.moves != 4 && o.moves != 8) throw InputError("--moves must be 4 or 8");
    q.diagonal_moves = o.moves == 8;
  }
  q.max_episodes = o.max_episodes;
  if (setup.spec.kind == PlannerKind::kFixedQ && setup.spec.episodes > static_cast<int>(kMaxEpisodes))
    throw InputError("--planner " + o.planner + ": at most " + std::to_string(kMaxEpisodes) + " episodes");
  setup.set->q.params() = q;
  setup.safety.risk_weight = o.risk_weight;
  setup.safety.robot_radius = o.robot_radius;
  setup.safety.risk_zone = o.risk_zone;
}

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
