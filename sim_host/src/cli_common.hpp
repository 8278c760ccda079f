#pragma once
// Helpers shared by the dqp-sim subcommands (plan, fly, bench); the planner
// and safety options themselves are shared with dqp-node (planner_options.hpp; through CLI11: planner_options_cli.hpp).
#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "planner_options_cli.hpp"
#include "world.hpp"

namespace dqp::sim {

// Start and goal from the options or the map's defaults, checked to lie inside
// the map. Throws InputError.
void resolve_endpoints(const MapSource& src, const std::string& start_opt, const std::string& goal_opt, Vec3& start,
                       Vec3& goal);


}  // namespace dqp::sim
