#pragma once
// The simulator playing an RPLIDAR A-series on a pseudo-terminal, for a
// dqp-node reading its own LIDAR (--lidar rplidar:PTY) in host-in-the-loop
// runs: it answers the requests as the device does (health, scan, stop,
// reset; the motor command taken and ignored) and, while scanning, streams
// the standard scan's samples as its head turns: each sample ray-cast at the
// time and pose it is measured at, clockwise from the vehicle's front, with
// the LIDAR's noise and dropouts (a dropout and no return are distance 0).
#include <string>

#include <dqp/rng.hpp>
#include <dqp/sim/lidar.hpp>

namespace dqp::sim {

class RplidarDevice {
 public:
  // Opens a pseudo-terminal and makes `link` a symbolic link to its device
  // (what the node opens); throws host::InputError when it cannot.
  RplidarDevice(const std::string& link, const LidarParams& params, RayCaster& world);
  ~RplidarDevice();
  RplidarDevice(const RplidarDevice&) = delete;
  RplidarDevice& operator=(const RplidarDevice&) = delete;

  // At time t with the vehicle at (position, yaw): answers what the node
  // asked since the last call and sends the samples measured up to t.
  void step(double t, const Vec3& position, double yaw);
  // Answers what the node asked (health, scan start, stop) at time t, and
  // sends no samples: before the flight begins.
  void serve_requests(double t) { answer(t); }
  int requests() const { return requests_; }
  long samples_sent() const { return samples_; }
  bool scanning() const { return scanning_; }

 private:
  void answer(double t);
  void send(const std::uint8_t* bytes, int n);

  std::string link_;
  LidarParams params_;
  RayCaster& world_;
  Rng rng_;
  int master_ = -1;
  bool scanning_ = false;
  double scan_start_t_ = 0.0;
  long next_sample_ = 0;  // samples measured since the scan began
  int requests_ = 0;
  long samples_ = 0;
  std::uint8_t request_[8]{};
  int request_have_ = 0;
};

}  // namespace dqp::sim
