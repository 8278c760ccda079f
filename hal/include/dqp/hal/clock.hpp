#pragma once
// The OS clocks: the monotonic one behind the core's Clock interface (plan
// timing and deadlines), and UTC, the time base of CAN receive timestamps.
#include <dqp/clock.hpp>

namespace dqp::hal {

class SteadyClock final : public Clock {
 public:
  std::int64_t now_ns() const override;
};

// CLOCK_REALTIME in microseconds: the clock SocketCAN stamps received frames
// with, so the node loop's time is taken from it too.
std::int64_t utc_now_us();

// CPU time the calling thread has used, ns: what its work took, without the
// time it waited or was preempted (a loaded or emulated machine's share).
std::int64_t thread_cpu_ns();

}  // namespace dqp::hal
