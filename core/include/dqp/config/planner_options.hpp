#pragma once
// The planner and flight options, defined once for dqp-sim (plan, fly,
// bench) and dqp-node: their fields, their declaration (names and help,
// driving both dqp-node's allocation-free OptionParser and CLI11 in the
// simulator, see sim_host/host/include/dqp/host/options_cli.hpp), and what they make of a planner
// and of the node's parameters. Allocation-free and exception-free: a value
// out of range is refused with one line in `why`.
#include <cstddef>
#include <cstdint>

#include <dqp/node/node_loop.hpp>
#include <dqp/planners/planning.hpp>
#include <dqp/config/fixed_text.hpp>
#include <dqp/config/option_range.hpp>

namespace dqp {

struct PlannerOptions {
  FixedText<32> planner = "dynamic-q";
  double resolution = 1.0;
  std::uint64_t seed = 1;
  double robot_radius = 0.4;
  double risk_zone = 1.0;
  double risk_weight = 0.25;
  // Q-learning: --paper selects paper mode, otherwise QParams::recommended();
  // each option below, when given, overrides that choice.
  bool paper = false;
  FixedText<16> q_init;
  FixedText<16> warm_start;
  FixedText<16> replay;
  FixedText<16> sweeping;
  FixedText<16> risk_discount;
  int moves = 0;
  int max_episodes = 3000;
  // The refinement's extras beyond the paper (refine.hpp): on by default, off
  // with --paper; each, when given, overrides that choice.
  FixedText<16> prune_margin;
  FixedText<16> extra_knots;
  FixedText<16> tighten;
  FixedText<16> spline_repair;
  FixedText<16> spline;
};

// "planner: dynamic-q, fixed-q:N, ..." (static storage).
const char* planner_option_help();

// Declares the options into `cmd`: an OptionParser, or the CLI11 adapter
// (anything with number / integer / flag / text).
template <class Cmd>
void declare_planner_options(Cmd& cmd, PlannerOptions& o) {
  cmd.text("--planner", o.planner, planner_option_help());
  cmd.number("--resolution", o.resolution,
             "planning grid cell size, m: 1 m (the paper's) where the map is known (plan, bench --mode plan, dqp-node, "
             "whose map a flight sets); 0.5 m in fly, whose LIDAR map needs the finer cells to keep doorways open. "
             "A 'no path' of plan names the resolution that opens the way when the grid closed it",
             Range::closed(0.01, 100));
  cmd.integer("--seed", o.seed, "random seed, 0..2^64-1 (same seed, same result)");
  cmd.number("--robot-radius", o.robot_radius,
             "the vehicle's radius, m: no path comes closer to an obstacle (in flight plus --margin)", Range::closed(0, 10));
  cmd.number("--risk-zone", o.risk_zone,
             "band beyond the robot radius where moves cost more, m (penalised, not forbidden; see --risk-weight)",
             Range::closed(0, 20));
  cmd.number("--risk-weight", o.risk_weight,
             "extra cost per metre inside the risk zone (to forbid it, raise --robot-radius)", Range::closed(0, 10));
  cmd.flag("--paper", o.paper,
           "the paper and nothing else: its Q-learning (4 moves, uniform init, W = the complexity, no warm start, "
           "replay, sweeping, risk discount or step cap; an episode at 100,000 steps fails the plan), its refinement "
           "(line-of-sight pruning over every node, a spline) and in missions one attempt per plan and no "
           "--margin; where the paper is silent, docs/q-learning.md");
  cmd.text("--q-init", o.q_init, "Q-table initialisation: uniform (paper) or potential (default)");
  cmd.text("--warm-start", o.warm_start, "replans reuse the Q-table: on (default) or off");
  cmd.text("--episode-replay", o.replay, "replay each Q episode backwards: on (default) or off");
  cmd.text("--sweeping", o.sweeping, "prioritised sweeping after every Q-learning step: on (default) or off");
  cmd.text("--risk-discount", o.risk_discount, "Q-learning discounts moves into the risk zone more: on (default) or off");
  cmd.text("--prune-margin", o.prune_margin,
           "the pruning's shortcuts keep 5 cm more than the planning clearance: on (default) or off");
  cmd.text("--extra-knots", o.extra_knots, "spline knots at most 2 m apart along the pruned path: on (default) or off");
  cmd.text("--tighten", o.tighten, "densify and re-prune the path onto obstacle corners: on (default) or off");
  cmd.text("--spline-repair", o.spline_repair, "more knots where the spline strays (else the polyline): on (default) or off");
  cmd.text("--spline", o.spline, "cubic spline through the pruned path (off: fly the polyline): on (default) or off");
  cmd.integer("--moves", o.moves, "Q-learning moves in 2D: 4 (the paper's) or 8 (with diagonals)", Range::closed(0, 8),
              "8, or 4 with --paper");
  cmd.integer("--max-episodes", o.max_episodes, "hard cap on Q-learning episodes per plan",
              Range::closed(1, static_cast<double>(kMaxEpisodes)));
}

// The planner the options choose and how it is configured: what a caller
// applies to its PlannerSet (the node's static one, the simulator's).
struct PlannerChoice {
  PlannerSpec spec;
  QParams q;
  RefineParams refine;
  SafetyParams safety;
  bool paper = false;  // --paper: the mission's extras off too (flight_margin, make_node_params)
};
// False, with one line in `why`, when a number lies outside its declared range.
[[nodiscard]] bool options_in_range(const PlannerOptions& o, char* why, std::size_t why_size);
// False, with one line in `why`, on an unknown planner or a value out of range.
[[nodiscard]] bool choose_planner(const PlannerOptions& o, PlannerChoice& out, char* why, std::size_t why_size);

// What a flight's options make of the node: the mission and refinement
// parameters, and the safety the map is built with (the robot radius plus
// the planning margin, room for tracking error).
struct FlightOptions {
  double speed = 2.0;            // cruise, m/s
  double flight_height = 3.2;    // m
  // m beyond the robot radius; kModeMargin: 0.15, or 0 with --paper (flight_margin)
  static constexpr double kModeMargin = -1.0;
  double margin = kModeMargin;
  bool charge_plan_time = false;
  double plan_deadline_ms = 0.0; // 0: none
  double blocked_wait_s = 10.0;  // no path left: how long to hold for the map to open one (--paper: 0)
  // The reflex's stop gap, m between the body and an obstacle it braked for
  // (kRobotRadius: the robot radius; 0: no reflex, the default while it
  // costs static missions time, docs/mission.md; --paper: none).
  static constexpr double kRobotRadius = -1.0;
  double reflex_gap = 0.0;
};

template <class Cmd>
void declare_flight_options(Cmd& cmd, FlightOptions& f) {
  cmd.number("--speed", f.speed,
             "cruise speed, m/s: the most the setpoints ask for (dqp-sim's flight controller also limits its "
             "velocity command to it)",
             Range::above(0, 10));
  cmd.number("--height", f.flight_height, "flight height of 2D missions, m", Range::above(0, 100));
  cmd.number("--margin", f.margin,
             "room for tracking error, m: missions plan --robot-radius + --margin from obstacles (-1: the mode's)",
             Range::closed_or(-1, 0, 5), "0.15, or 0 with --paper");
  cmd.flag("--charge-plan-time", f.charge_plan_time,
           "the vehicle keeps flying the old trajectory while a replan runs (measured time)");
  cmd.number("--plan-deadline-ms", f.plan_deadline_ms,
             "wall-clock deadline of a plan, ms: then the best path so far, or a hold (0: none)",
             Range::closed(0, 600000));
  cmd.number("--blocked-wait", f.blocked_wait_s,
             "when no path is left mid-flight, hold this long, s, planning again whenever the map frees cells (a "
             "passage someone stands in), before the mission fails (0: fail at once; --paper: 0)",
             Range::closed(0, 3600));
  cmd.number("--reflex-gap", f.reflex_gap,
             "the reflex brakes, from the latest scan, so the vehicle stops with this much room between its body and "
             "what lies along its commanded velocity, m (-1: the robot radius; 0: no reflex; --paper: none)",
             Range::closed_or(-1, 0, 5));
}

// False, with one line in `why`, for a value out of its range.
[[nodiscard]] bool flight_options_valid(const FlightOptions& f, char* why, std::size_t why_size);
NodeParams make_node_params(const PlannerChoice& choice, const FlightOptions& f, std::uint64_t seed);
SafetyParams planning_safety(const PlannerChoice& choice, const FlightOptions& f);
// The planning margin a flight uses: --margin, or the mode's (0.15 m; the
// paper plans at the robot radius alone).
double flight_margin(const PlannerChoice& choice, const FlightOptions& f);

}  // namespace dqp
