#pragma once
// The OS monotonic clock, behind the core's Clock interface.
#include "dqp/clock.hpp"

namespace dqp::hal {

class SteadyClock final : public Clock {
 public:
  std::int64_t now_ns() const override;
};

}  // namespace dqp::hal
