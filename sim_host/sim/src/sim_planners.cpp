#include <dqp/sim/sim_planners.hpp>

#include <cstring>

#include <dqp/host/input_error.hpp>
#include <dqp/sim/ompl_peer.hpp>

namespace dqp::sim {

namespace {

std::string all_planner_names() { return std::string(planner_names()) + ", " + ompl_planner_names(); }

// The name parsed as an OMPL peer, or false when it is a core planner's.
bool ompl_spec(const std::string& name, const char* option, OmplSpec& spec) {
  if (name.size() >= 32) throw host::InputError(std::string(option) + ": planner name '" + name.substr(0, 40) + "...' too long");
  PlannerSpec core;
  if (parse_planner(name.c_str(), core)) return false;
  if (parse_ompl_planner(name, spec)) return true;
  if (name.rfind("fixed-q:", 0) == 0) return false;  // host::configure_planners says what N must be
  throw host::InputError(std::string(option) + " '" + name + "': unknown planner; valid: " + all_planner_names());
}

}  // namespace

void add_sim_planner_options(CLI::App& cmd, PlannerOptions& o) {
  host::add_planner_options(cmd, o);
  cmd.get_option("--planner")->description("planner: " + all_planner_names());
}

void check_planner_name(const std::string& name, const char* option) {
  OmplSpec spec;
  if (ompl_spec(name, option, spec)) return;
  PlannerSpec core;
  if (!parse_planner(name.c_str(), core))
    throw host::InputError(std::string(option) + " '" + name + "': unknown planner; valid: " + all_planner_names());
}

void configure_sim_planners(const PlannerOptions& o, host::PlannerSetup& setup) {
  OmplSpec spec;
  if (!ompl_spec(o.planner.c_str(), "--planner", spec)) {
    host::configure_planners(o, setup);
    return;
  }
  // Every other option (safety, refinement) as for the core's sampling planner.
  PlannerOptions core = o;
  (void)core.planner.assign("rrt");
  host::configure_planners(core, setup);
  setup.external = make_ompl_planner(spec);
}

}  // namespace dqp::sim
