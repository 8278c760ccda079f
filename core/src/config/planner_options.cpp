#include <dqp/config/planner_options.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>

namespace dqp {

const char* planner_option_help() {
  static char help[256];
  std::snprintf(help, sizeof help, "planner: %s", planner_names());
  return help;
}

namespace {

// "on" / "off" / "" (not given: keep `out`).
bool on_off(const FixedText<16>& v, const char* option, bool& out, char* why, std::size_t n) {
  if (v.empty()) return true;
  if (!(v == "on") && !(v == "off")) {
    std::snprintf(why, n, "%s '%s': expected on or off", option, v.c_str());
    return false;
  }
  out = v == "on";
  return true;
}

}  // namespace

bool options_in_range(const PlannerOptions& o, char* why, std::size_t n) {
  PlannerOptions copy = o;  // the declaration binds non-const fields; the checker only reads them
  RangeChecker check{why, n};
  declare_planner_options(check, copy);
  return check.ok;
}

bool choose_planner(const PlannerOptions& o, PlannerChoice& out, char* why, std::size_t n) {
  auto fail = [&](const char* text) {
    std::snprintf(why, n, "%s", text);
    return false;
  };
  if (!parse_planner(o.planner.c_str(), out.spec)) {
    if (std::strncmp(o.planner.c_str(), "fixed-q:", 8) == 0)
      std::snprintf(why, n, "--planner '%s': the episode count N of fixed-q:N must be a whole number 1..%zu",
                    o.planner.c_str(), kMaxEpisodes);
    else
      std::snprintf(why, n, "--planner '%s': unknown planner; valid: %s", o.planner.c_str(), planner_names());
    return false;
  }
  if (!options_in_range(o, why, n)) return false;
  QParams q = o.paper ? QParams::paper() : QParams::recommended();
  if (!o.q_init.empty()) {
    if (!(o.q_init == "uniform") && !(o.q_init == "potential")) {
      std::snprintf(why, n, "--q-init '%s': expected uniform or potential", o.q_init.c_str());
      return false;
    }
    q.init = o.q_init == "uniform" ? QInit::kUniform : QInit::kPotential;
  }
  if (!on_off(o.warm_start, "--warm-start", q.warm_start, why, n)) return false;
  if (!on_off(o.replay, "--episode-replay", q.backward_replay, why, n)) return false;
  if (!on_off(o.sweeping, "--sweeping", q.prioritised_sweeping, why, n)) return false;
  if (!on_off(o.risk_discount, "--risk-discount", q.risk_discount, why, n)) return false;
  RefineParams refine = o.paper ? RefineParams::paper() : RefineParams{};
  const RefineParams extras{};  // what "on" means: the defaults
  bool margin = refine.prune_margin_m > 0, knots = refine.max_knot_spacing_m > 0, tighten = refine.tighten_rounds > 0,
       repair = refine.spline_repair_rounds > 0;
  if (!on_off(o.prune_margin, "--prune-margin", margin, why, n) || !on_off(o.extra_knots, "--extra-knots", knots, why, n) ||
      !on_off(o.tighten, "--tighten", tighten, why, n) || !on_off(o.spline_repair, "--spline-repair", repair, why, n) ||
      !on_off(o.spline, "--spline", refine.smooth, why, n))
    return false;
  refine.prune_margin_m = margin ? extras.prune_margin_m : 0.0;
  refine.max_knot_spacing_m = knots ? extras.max_knot_spacing_m : 0.0;
  refine.tighten_rounds = tighten ? extras.tighten_rounds : 0;
  refine.spline_repair_rounds = repair ? extras.spline_repair_rounds : 0;
  if (o.moves != 0) {
    if (o.moves != 4 && o.moves != 8) return fail("--moves must be 4 or 8");
    q.diagonal_moves = o.moves == 8;
  }
  q.max_episodes = o.max_episodes;
  if (out.spec.kind == PlannerKind::kFixedQ && out.spec.episodes > static_cast<int>(kMaxEpisodes)) {
    std::snprintf(why, n, "--planner %s: at most %zu episodes", o.planner.c_str(), kMaxEpisodes);
    return false;
  }
  out.q = q;
  out.refine = refine;
  out.paper = o.paper;
  out.safety.risk_weight = o.risk_weight;
  out.safety.robot_radius = o.robot_radius;
  out.safety.risk_zone = o.risk_zone;
  return true;
}

bool flight_options_valid(const FlightOptions& f, char* why, std::size_t n) {
  FlightOptions copy = f;  // the declaration binds non-const fields; the checker only reads them
  RangeChecker check{why, n};
  declare_flight_options(check, copy);
  return check.ok;
}

double flight_margin(const PlannerChoice& choice, const FlightOptions& f) {
  if (f.margin >= 0.0) return f.margin;
  return choice.paper ? 0.0 : 0.15;
}

SafetyParams planning_safety(const PlannerChoice& choice, const FlightOptions& f) {
  SafetyParams s = choice.safety;
  s.robot_radius += flight_margin(choice, f);
  return s;
}

NodeParams make_node_params(const PlannerChoice& choice, const FlightOptions& f, std::uint64_t seed) {
  NodeParams p;
  p.refine = choice.refine;
  p.mission.cruise_speed = f.speed;
  p.mission.flight_height = f.flight_height;
  p.mission.charge_plan_time = f.charge_plan_time;
  p.mission.plan_deadline_ms = f.plan_deadline_ms;
  p.mission.seed = seed;
  p.mission.blocked_wait_s = f.blocked_wait_s;
  p.reflex.robot_radius = choice.safety.robot_radius;
  p.reflex.stop_gap = f.reflex_gap == FlightOptions::kRobotRadius ? choice.safety.robot_radius : f.reflex_gap;
  p.reflex.decel = p.mission.brake_decel;
  p.reflex.enabled = f.reflex_gap != 0.0;
  if (choice.paper) {  // the paper plans once; a failed plan fails the mission; it has no reflex
    p.mission.max_plan_attempts = 1;
    p.mission.blocked_wait_s = 0.0;
    p.reflex.enabled = false;
  }
  if (flight_margin(choice, f) > 0.0) p.mission.tight_radius = choice.safety.robot_radius;  // planning_safety adds the margin
  return p;
}

}  // namespace dqp
