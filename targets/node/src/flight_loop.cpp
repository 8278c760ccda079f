#include <dqp/target/flight_loop.hpp>

#include <algorithm>

#include <dqp/hal/heap_watch.hpp>

namespace dqp::node {

RunFigures run_flight_loop(NodeLoop& node, hal::PumpedLink& link, const hal::SteadyClock& clock,
                           std::int64_t origin_us, const std::atomic<bool>& stop, const FlightLimits& limits) {
  const hal::HeapWatchScope no_heap_from_here;
  constexpr double kSettle_s = 0.001;
  auto node_now = [&]() { return static_cast<double>(hal::utc_now_us() - origin_us) * 1e-6 - kSettle_s; };
  RunFigures fig;
  const std::int64_t t0 = clock.now_ns();
  double last_setpoint = -1.0, done_at = -1.0;
  std::uint32_t setpoints = 0;
  while (!stop.load()) {
    const double wait_s = std::clamp(node.next_event_s() - node_now(), 0.0, 0.005);
    link.pump(static_cast<std::int64_t>(wait_s * 1e9));
    const std::int64_t before = clock.now_ns(), cpu_before = hal::thread_cpu_ns();
    const double now = node_now();
    // Every frame received by `now` is in the socket by now: read them all
    // before the step runs the events up to `now`, so each event sees exactly
    // the inputs timestamped before it, as a replay of the log does. (A stall
    // between the pump above and the clock reading, on a loaded VM, once let a
    // setpoint miss a scan that the replay then took: the replay diverged.)
    link.pump(0);
    node.step(now, link);
    fig.largest_step_s = std::max(fig.largest_step_s, static_cast<double>(clock.now_ns() - before) * 1e-9);
    fig.largest_step_cpu_s = std::max(fig.largest_step_cpu_s, static_cast<double>(hal::thread_cpu_ns() - cpu_before) * 1e-9);
    if (node.setpoints_sent() != setpoints) {
      if (last_setpoint >= 0) fig.largest_setpoint_interval_s = std::max(fig.largest_setpoint_interval_s, now - last_setpoint);
      last_setpoint = now;
      setpoints = node.setpoints_sent();
    }
    // Done once reached or failed (a failsafe hold after the vehicle went quiet does not undo it).
    const bool done = node.mode() == protocol::NodeMode::kReached || node.mode() == protocol::NodeMode::kFailed;
    if (done && done_at < 0) {
      done_at = now;
      fig.failsafe_holds = node.failsafe_entries();
    }
    if (limits.exit_when_done && done_at >= 0 && now - done_at > 1.0) break;  // a second of status for the vehicle to see
    if (limits.duration_s > 0 && static_cast<double>(clock.now_ns() - t0) * 1e-9 >= limits.duration_s) break;
  }
  fig.runtime_s = static_cast<double>(clock.now_ns() - t0) * 1e-9;
  return fig;
}

}  // namespace dqp::node
