#pragma once
// A monotonic time source. Declared here, implemented outside (hal/), so the
// core can time its plans without touching the OS.
#include <cstdint>

namespace dqp {

class Clock {
 public:
  virtual std::int64_t now_ns() const = 0;

 protected:
  ~Clock() = default;
};

// When a plan must end. The planners look at it between bounded pieces of
// work (a Q-learning episode or 4096 of its steps, 64 RRT iterations, one PSO
// iteration) and return the best they have when it has passed. No clock: no
// deadline (simulated time, where a plan takes no time).
struct Deadline {
  const Clock* clock = nullptr;
  std::int64_t at_ns = 0;
  bool expired() const { return clock != nullptr && clock->now_ns() >= at_ns; }
};

}  // namespace dqp
