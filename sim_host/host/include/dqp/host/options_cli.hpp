#pragma once
// The planner and flight options in dqp-sim: the one declaration of
// planner_options.hpp through CLI11, and the simulator's conveniences
// around it (a heap-allocated planner set, exceptions for bad input, the
// node options of a flight). Outside the node: may allocate and throw
// InputError.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include <dqp/config/node_setup.hpp>
#include <dqp/config/planner_options.hpp>

namespace dqp::host {

// "X,Y" or "X,Y,Z" in metres. Throws InputError naming `option`.
Vec3 parse_point(const std::string& text, const std::string& option);

// CLI11's check of a declared range (its own CLI::Range lets NaN through):
// "--wind 1e9: out of range [0, 50]"; the range is shown in --help.
CLI::Validator in_range(const Range& range, bool integer = false);

void add_planner_options(CLI::App& cmd, PlannerOptions& o);
void add_flight_options(CLI::App& cmd, FlightOptions& f);
// dqp-node's options (the area, planner, flight, timeouts): dqp-replay takes a
// flight's node-args.txt with them.
void add_node_setup_options(CLI::App& cmd, node::NodeSetupOptions& o);

// The chosen planner with a configured planner set (heap-allocated here,
// outside the core: the objects are large).
struct PlannerSetup : PlannerChoice {
  std::unique_ptr<PlannerSet> set = std::make_unique<PlannerSet>();
  // A planner from outside the core (dqp-sim's OMPL peers): when set, it is
  // the one planner() returns, with the set's refiner.
  std::shared_ptr<Planner> external;
  Planner& planner();
};
// Throws InputError on an unknown planner or option value.
void configure_planners(const PlannerOptions& o, PlannerSetup& setup);
// Throws InputError for a value out of its range.
void check_flight_options(const FlightOptions& f);

// The command-line arguments that give another program (dqp-node) the same
// planner and flight options: what `dqp-sim fly --node-args` prints.
std::vector<std::string> option_args(const PlannerOptions& o, const FlightOptions& f);
// The flight options that differ from their defaults, as " name=value ...".
std::string flight_options_changed(const FlightOptions& f);

}  // namespace dqp::host
