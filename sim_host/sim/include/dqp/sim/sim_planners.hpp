#pragma once
// The planners dqp-sim offers: the core's (planning.hpp) and, in a build with
// OMPL, the OMPL peers (ompl_peer.hpp). One place that turns a --planner or
// --planners name into a configured PlannerSetup for plan, fly and bench.
#include <CLI/CLI.hpp>
#include <string>

#include <dqp/host/options_cli.hpp>

namespace dqp::sim {

// add_planner_options, with --planner's help naming the OMPL peers too.
void add_sim_planner_options(CLI::App& cmd, PlannerOptions& o);
// configure_planners, with the OMPL peers besides the core's planners. Throws
// InputError for an unknown name or a bad option value.
void configure_sim_planners(const PlannerOptions& o, host::PlannerSetup& setup);
// Throws InputError, naming `option`, when `name` is no planner dqp-sim has.
void check_planner_name(const std::string& name, const char* option);

}  // namespace dqp::sim
