#pragma once
// A vehicle link the node's event loop drives: pump() waits for and reads
// its inputs, poll() (the core's VehicleLink) hands them out by time. The
// bus link is one; the link with the node's own LIDAR wraps it.
#include <cstdint>

#include <dqp/node/ports.hpp>

namespace dqp::hal {

class PumpedLink : public VehicleLink {
 public:
  // Waits up to timeout_ns for input, then reads what is there; returns the
  // inputs read (frames, sweeps).
  virtual int pump(std::int64_t timeout_ns) = 0;

 protected:
  ~PumpedLink() = default;
};

}  // namespace dqp::hal
