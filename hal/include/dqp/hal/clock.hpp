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

}  // namespace dqp::hal
