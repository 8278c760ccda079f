#pragma once
// Options and helpers shared by the dqp-sim subcommands (plan, fly, bench):
// one definition of every planner and safety option, parsed the same way.
#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>

#include "dqp/planning.hpp"
#include "world.hpp"

namespace dqp::sim {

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

// Start and goal from the options or the map's defaults, checked to lie inside
// the map. Throws InputError.
void resolve_endpoints(const MapSource& src, const std::string& start_opt, const std::string& goal_opt, Vec3& start,
                       Vec3& goal);


}  // namespace dqp::sim
