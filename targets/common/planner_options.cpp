#include "planner_options.hpp"

#include <cmath>
#include <sstream>
#include <tuple>

#include "input_error.hpp"

namespace dqp {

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
  cmd.add_option("--episode-replay", o.replay, "replay each Q episode backwards: on (default) or off");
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
  on_off(o.replay, "--episode-replay", q.backward_replay);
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

void add_flight_options(CLI::App& cmd, FlightOptions& f) {
  cmd.add_option("--speed", f.speed, "cruise speed, m/s")->capture_default_str();
  cmd.add_option("--height", f.flight_height, "flight height of 2D missions, m")->capture_default_str();
  cmd.add_option("--margin", f.margin, "planning clearance beyond the robot radius, m")->capture_default_str();
  cmd.add_flag("--charge-plan-time", f.charge_plan_time,
               "the vehicle keeps flying the old trajectory while a replan runs (measured time)");
  cmd.add_option("--plan-deadline-ms", f.plan_deadline_ms,
                 "wall-clock deadline of a plan, ms: then the best path so far, or a hold (0: none)")
      ->capture_default_str();
}

void check_flight_options(const FlightOptions& f) {
  if (!(f.speed > 0 && f.speed <= 10)) throw InputError("--speed must be in (0, 10] m/s");
  if (!(f.margin >= 0) || !std::isfinite(f.margin)) throw InputError("--margin must be >= 0 m");
  if (!(f.flight_height > 0 && f.flight_height <= 100)) throw InputError("--height must be in (0, 100] m");
  if (!(f.plan_deadline_ms >= 0 && f.plan_deadline_ms <= 600000))
    throw InputError("--plan-deadline-ms must be in [0, 600000] ms");
}

std::vector<std::string> option_args(const PlannerOptions& o, const FlightOptions& f) {
  auto num = [](double v) {
    std::ostringstream s;
    s.precision(15);  // the value as typed: 0.4, not 0.40000000000000002
    s << v;
    return s.str();
  };
  std::vector<std::string> a = {"--planner", o.planner, "--resolution", num(o.resolution), "--seed", std::to_string(o.seed),
                                "--robot-radius", num(o.robot_radius), "--risk-zone", num(o.risk_zone), "--risk-weight",
                                num(o.risk_weight), "--max-episodes", std::to_string(o.max_episodes), "--speed",
                                num(f.speed), "--height", num(f.flight_height), "--margin", num(f.margin)};
  // 0 (no deadline) is what simulated time needs; the node then keeps its own default.
  if (f.plan_deadline_ms > 0) a.insert(a.end(), {"--plan-deadline-ms", num(f.plan_deadline_ms)});
  if (o.paper) a.push_back("--paper");
  for (const auto& [name, value] : {std::pair{"--q-init", o.q_init}, {"--warm-start", o.warm_start}, {"--episode-replay", o.replay}})
    if (!value.empty()) a.insert(a.end(), {name, value});
  if (o.moves != 0) a.insert(a.end(), {"--moves", std::to_string(o.moves)});
  if (f.charge_plan_time) a.push_back("--charge-plan-time");
  return a;
}

std::string flight_options_changed(const FlightOptions& f) {
  const FlightOptions d;
  std::string out;
  char buf[64];
  for (const auto& [name, v, dv] : {std::tuple{"speed", f.speed, d.speed}, {"height", f.flight_height, d.flight_height},
                                    {"margin", f.margin, d.margin}, {"plan-deadline-ms", f.plan_deadline_ms, d.plan_deadline_ms}}) {
    if (v == dv) continue;
    std::snprintf(buf, sizeof buf, " %s=%g", name, v);
    out += buf;
  }
  if (f.charge_plan_time) out += " charge-plan-time";
  return out;
}

SafetyParams planning_safety(const PlannerSetup& setup, const FlightOptions& f) {
  SafetyParams s = setup.safety;
  s.robot_radius += f.margin;
  return s;
}

NodeParams make_node_params(const PlannerSetup& setup, const FlightOptions& f, std::uint64_t seed) {
  NodeParams p;
  p.refine = setup.refine;
  p.mission.cruise_speed = f.speed;
  p.mission.flight_height = f.flight_height;
  p.mission.charge_plan_time = f.charge_plan_time;
  p.mission.plan_deadline_ms = f.plan_deadline_ms;
  p.mission.seed = seed;
  return p;
}

}  // namespace dqp
