#pragma once
// Time source for the callers of the core (the core itself never reads a clock:
// it is given timestamps, so it stays deterministic).
#include <cstdint>

namespace dqp::hal {

class Clock {
 public:
  virtual std::int64_t now_ns() const = 0;  // monotonic
  double now_s() const { return static_cast<double>(now_ns()) * 1e-9; }

 protected:
  ~Clock() = default;
};

// The OS monotonic clock.
class SteadyClock final : public Clock {
 public:
  std::int64_t now_ns() const override;
};

}  // namespace dqp::hal
