#pragma once
// OMPL's sampling-based planners as peers in dqp-sim's plans, flights and
// benchmarks (never on the vehicle: OMPL allocates and throws). They implement
// the core's Planner interface, so they plan on the same GridMap with the same
// clearance test as every dqp planner (GridMap::segment_clear at the map's
// robot radius, exact to the obstacle sub-cells), and what they return goes
// through the same refinement (plan_path: pruning, tightening, spline).
//
// Each plan builds a fresh OMPL problem over the current map (a mission's map
// changes between replans) and solves it until an exact solution is found
// (RRTConnect) or the per-plan time limit passes (the anytime planners keep
// improving until then), or the mission's plan deadline passes, whichever is
// first. Uniform samples come from the plan's seeded generator, so RRTConnect
// (which stops at its first solution) plans the same path for the same seed;
// the anytime planners' results depend on how many samples fit in the limit
// on this machine, and their informed sampling and goal bias use OMPL's own
// process-wide generator: not reproducible from the seed.
#include <memory>
#include <string>

#include <dqp/planners/planner.hpp>

namespace dqp::sim {

enum class OmplAlgorithm { kRrtStar, kRrtConnect, kInformedRrtStar, kBitStar };

struct OmplSpec {
  OmplAlgorithm algorithm = OmplAlgorithm::kRrtStar;
  double time_limit_ms = 50.0;  // per plan
};

// True when `name` names an OMPL peer: ompl-rrtstar, ompl-rrtconnect,
// ompl-informed-rrtstar or ompl-bitstar, optionally with ":MS", the time limit
// per plan in milliseconds (1..60000). False for any other name. Throws
// InputError for a name that starts with "ompl-" but is not one of these.
bool parse_ompl_planner(const std::string& name, OmplSpec& out);
// "ompl-rrtstar[:MS], ompl-rrtconnect[:MS], ..." for --help and errors.
const char* ompl_planner_names();

// The planner for `spec`: a Planner whose find_path returns kNoPath when no
// exact solution was found within the limit (an approximate one is not a
// path) and sets deadline_cut when the mission's deadline ended it; it fills
// tree_size (vertices of the planner's graph) and best_cost (the solution's
// length before refinement). static_bytes() counts the object only: OMPL's
// storage is on the heap, per plan (the benchmark's peak RSS shows it).
std::shared_ptr<Planner> make_ompl_planner(const OmplSpec& spec);

// False in a dqp-sim built without OMPL (DQP_WITH_OMPL=OFF, the cross builds):
// there every ompl- name is refused with that reason.
bool have_ompl();

}  // namespace dqp::sim
