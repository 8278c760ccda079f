#pragma once
// The planner and safety options, one definition shared by dqp-sim (plan,
// fly, bench) and dqp-node, parsed the same way; and the node parameters a
// flight's options make. Outside the core: may allocate and throw InputError.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "dqp/node/node_loop.hpp"
#include "dqp/planning.hpp"

namespace dqp {

// "X,Y" or "X,Y,Z" in metres. Throws InputError naming `option`.
Vec3 parse_point(const std::string& text, const std::string& option);

struct PlannerOptions {
  std::string planner = "dynamic-q";
  double resolution = 1.0;
  std::uint64_t seed = 1;
  double robot_radius = 0.4;
  double risk_zone = 1.0;
  double risk_weight = 0.25;
  // Q-learning: --paper selects paper mode, otherwise QParams::recommended();
  // each option below, when given, overrides that choice.
  bool paper = false;
  std::string q_init;
  std::string warm_start;
  std::string replay;
  int moves = 0;
  int max_episodes = 3000;
};

void add_planner_options(CLI::App& cmd, PlannerOptions& o);

// Parsed planner choice and the configured planner set (heap-allocated here,
// outside the core: the objects are large).
struct PlannerSetup {
  PlannerSpec spec;
  std::unique_ptr<PlannerSet> set = std::make_unique<PlannerSet>();
  RefineParams refine;
  SafetyParams safety;
  Planner& planner();
};
// Throws InputError on an unknown planner or option value.
void configure_planners(const PlannerOptions& o, PlannerSetup& setup);

// What a flight's options make of the node: the mission and refinement
// parameters, and the safety the map is built with (the robot radius plus
// the planning margin, room for tracking error).
struct FlightOptions {
  double speed = 2.0;            // cruise, m/s
  double flight_height = 3.2;    // m
  double margin = 0.15;          // m beyond the robot radius
  bool charge_plan_time = false;
  double plan_deadline_ms = 0.0; // 0: none
};
void add_flight_options(CLI::App& cmd, FlightOptions& f);
// Throws InputError for a value out of its range.
void check_flight_options(const FlightOptions& f);
NodeParams make_node_params(const PlannerSetup& setup, const FlightOptions& f, std::uint64_t seed);
// The command-line arguments that give another program (dqp-node) the same
// planner and flight options: what `dqp-sim fly --node-args` prints.
std::vector<std::string> option_args(const PlannerOptions& o, const FlightOptions& f);
// The flight options that differ from their defaults, as " name=value ...".
std::string flight_options_changed(const FlightOptions& f);
SafetyParams planning_safety(const PlannerSetup& setup, const FlightOptions& f);

}  // namespace dqp
