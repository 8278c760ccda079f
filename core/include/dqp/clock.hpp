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

}  // namespace dqp
