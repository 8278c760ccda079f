#pragma once
// Simulated RPLidar-like 2D 360-degree LIDAR: ray-cast against a world the
// caller provides, Gaussian range noise, random dropouts, a fixed scan rate.
#include <cstdint>

#include <dqp/node/ports.hpp>
#include <dqp/rng.hpp>

namespace dqp::sim {

// What the simulated LIDAR looks at (the simulator's truth map and its
// movers) and where it is.
class RayCaster {
 public:
  // Called before each scan's rays: the world as it is at time t.
  virtual void set_time(double t) = 0;
  // Distance from (x, y) along `angle` to the first obstacle, at most max_range.
  virtual double cast(double x, double y, double angle, double max_range) const = 0;

 protected:
  ~RayCaster() = default;
};
class PoseSource {
 public:
  virtual Vec3 position() const = 0;
  virtual double yaw() const = 0;

 protected:
  ~PoseSource() = default;
};

struct LidarParams {
  int beams = 360;
  double range_max = 10.0;    // m, as the paper's RPLidar launch
  double rate_hz = 10.0;
  double noise_sigma = 0.02;  // m, Gaussian range noise
  double dropout = 0.01;      // probability a beam returns nothing
  std::uint64_t seed = 1;
};

class SimulatedLidar final : public dqp::RangeSensor {
 public:
  SimulatedLidar(const LidarParams& params, RayCaster& world, const PoseSource& pose);
  bool poll(double t, Scan& scan) override;
  const LidarParams& params() const { return params_; }

 private:
  double gaussian();

  LidarParams params_;
  RayCaster& world_;
  const PoseSource& pose_;
  Rng rng_;
  double next_scan_t_ = 0.0;
};

}  // namespace dqp::sim
