#pragma once
// The node's own LIDAR: an RPLIDAR A-series on a serial port (rplidar.hpp
// decodes it). pump() reads what arrived and drives the device: stop, health
// check, scan start; a device that stops sending valid samples for
// `silence_s` (unplugged, stalled, only garbage) is restarted the same way,
// as is one whose health says error (after a reset). While it is silent no
// sweep comes, so the node holds as it does for lost bus scans
// (--scan-timeout-ms). Allocation-free; single-threaded (the node loop's).
#include <cstdint>

#include <dqp/hal/rplidar.hpp>
#include <dqp/hal/serial_port.hpp>
#include <dqp/map/scan.hpp>
#include <dqp/protocol/messages.hpp>

namespace dqp::hal {

// A source of sweeps the node reads itself (not from the bus), by time.
class SweepSource {
 public:
  // Reads and drives the sensor at node time now_s (the latest vehicle state
  // is given where known, for a sensor that needs the pose); true when a
  // sweep is complete, which take() then gives (its beams and ranges).
  [[nodiscard]] virtual bool pump(double now_s, const protocol::VehicleState* latest) = 0;
  virtual void take(Scan& scan) const = 0;
  // How long the latest sweep took (a rotation), s: its beams were measured
  // over that time before it completed. 0 for an instantaneous one.
  virtual double sweep_duration_s() const = 0;

 protected:
  ~SweepSource() = default;
};

// A sweep of `beams` beams round the whole circle, counter-clockwise from
// the vehicle's front: the node's own LIDARs' scans (stamp and pose the
// caller's).
void fill_full_circle(Scan& scan, const float* ranges, int beams, double range_max_m);

struct RplidarSettings {
  int bins = 360;               // beams of a sweep (1 degree)
  double range_max_m = 12.0;    // A1 and A2M8: 12 m
  double silence_s = 1.0;       // no valid sample this long: restart the device
  std::uint16_t motor_pwm = 660;  // A2/A3 motor speed (SLAMTEC's default)
};

struct RplidarCounters {
  std::uint32_t sweeps = 0;
  std::uint32_t restarts = 0;         // stop + health + scan again after a silence or an error
  std::uint32_t health_errors = 0;    // health said error: the device was reset
  std::uint32_t health_warnings = 0;  // health said warning: scanned anyway
  std::uint32_t bad_samples = 0;      // windows whose check bits failed
  std::uint32_t discarded_bytes = 0;
  std::uint32_t write_failures = 0;
};

class RplidarSensor final : public SweepSource {
 public:
  RplidarSensor(ByteStream& device, const RplidarSettings& settings);
  bool pump(double now_s, const protocol::VehicleState* latest) override;
  void take(Scan& scan) const override { sweep_.take(scan); }  // its beams and ranges
  double sweep_duration_s() const override { return sweep_duration_s_; }
  RplidarCounters counters() const;
  bool scanning() const { return phase_ == Phase::kScanning; }

 private:
  enum class Phase : std::uint8_t { kStart, kStopped, kHealth, kScanning, kResetting };
  void request(rplidar::Command command, const std::uint8_t* payload = nullptr, int n = 0);
  void restart(double now_s);
  void advance(double now_s);
  bool on_event(rplidar::Decoder::Event e, double now_s);

  ByteStream& device_;
  RplidarSettings settings_;
  rplidar::Decoder decoder_;
  rplidar::SweepBuilder sweep_;
  Phase phase_ = Phase::kStart;
  double phase_at_ = 0.0;
  double last_sample_at_ = 0.0;
  double last_sweep_at_ = -1.0, sweep_duration_s_ = 0.0;
  RplidarCounters counters_{};
};

}  // namespace dqp::hal
