#pragma once
// What dqp-node and dqp-replay share: the options that configure the node
// loop (the area, the planner and flight options, the timeouts), declared
// once, and the start-up that turns them into a configured map, planner and
// node parameters. Allocation-free and exception-free, so dqp-node needs no
// heap from its first instruction (docs/budgets.md, heap budget).
#include <cstddef>

#include <dqp/node/node_loop.hpp>
#include <dqp/config/fixed_text.hpp>
#include <dqp/config/planner_options.hpp>

namespace dqp::node {

struct NodeSetupOptions {
  FixedText<160> area;  // "XMIN,YMIN,XMAX,YMAX"
  PlannerOptions planner;
  FlightOptions flight;
  double input_timeout_ms = 200.0;
  double scan_timeout_ms = 500.0;
};

template <class Cmd>
void declare_node_setup_options(Cmd& cmd, NodeSetupOptions& o) {
  cmd.text("--area", o.area, "the area the node maps and plans in: XMIN,YMIN,XMAX,YMAX, m");
  declare_planner_options(cmd, o.planner);
  declare_flight_options(cmd, o.flight);
  cmd.number("--input-timeout-ms", o.input_timeout_ms, "hold when the vehicle state stops for this long, ms",
             Range::closed(20, 10000));
  cmd.number("--scan-timeout-ms", o.scan_timeout_ms, "hold when no scan arrives for this long while flying, ms",
             Range::closed(50, 10000));
}

// Checks the options, chooses and configures the planner in `planners`, sets
// `storage.map` to the area at the planner's resolution, all unknown, and
// fills `params` (real time: a plan takes the time it takes). False, with one
// line in `why`, on any bad value, before anything is configured.
[[nodiscard]] bool prepare(const NodeSetupOptions& o, NodeStorage& storage, PlannerSet& planners, Planner*& planner,
                           NodeParams& params, char* why, std::size_t why_size);

}  // namespace dqp::node
