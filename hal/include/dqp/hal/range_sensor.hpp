#pragma once
// A source of LIDAR scans: the simulated LIDAR here, the CAN bus later. Both
// deliver the core's Scan type.
#include "dqp/scan.hpp"

namespace dqp::hal {

class RangeSensor {
 public:
  // Fills `scan` and returns true when a new sweep is due at time t (s).
  virtual bool poll(double t, Scan& scan) = 0;

 protected:
  ~RangeSensor() = default;
};

}  // namespace dqp::hal
