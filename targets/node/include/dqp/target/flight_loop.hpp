#pragma once
// dqp-node's event loop in flight: wait for frames or the next output, run
// the core's node loop up to now, until stopped. The one event loop of the
// node. Allocation-free and exception-free (the heap budget checks this
// file's object and every call reachable from run_flight_loop in the linked
// dqp-node; a malloc interposer counts what it allocates in a mission: 0).
#include <atomic>
#include <cstdint>

#include <dqp/hal/pumped_link.hpp>
#include <dqp/hal/clock.hpp>
#include <dqp/node/node_loop.hpp>

namespace dqp::node {

struct FlightLimits {
  double duration_s = 0.0;      // stop after this long (0: until `stop`)
  bool exit_when_done = false;  // stop a second after the mission is reached or has failed
};

struct RunFigures {
  int failsafe_holds = -1;  // during the mission (-1: it has not ended); the hold when the vehicle goes quiet after it does not count
  double largest_setpoint_interval_s = 0.0;
  double largest_step_s = 0.0;      // one step of the node loop, wall time
  double largest_step_cpu_s = 0.0;  // ... and the CPU time it took (its own work: no waits, no preemption)
  double runtime_s = 0.0;
};

// Node time runs on the frames' receive clock (UTC) from `origin_us` (a whole
// second); outputs are computed a settling time behind it, so every frame
// stamped before an output's time is in before it is computed.
[[gnu::noinline]] RunFigures run_flight_loop(NodeLoop& node, hal::PumpedLink& link, const hal::SteadyClock& clock,
                                             std::int64_t origin_us, const std::atomic<bool>& stop,
                                             const FlightLimits& limits);

}  // namespace dqp::node
