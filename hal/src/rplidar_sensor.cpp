#include <dqp/hal/rplidar_sensor.hpp>

#include <algorithm>
#include <cmath>

namespace dqp::hal {

namespace {
constexpr double kAfterStop_s = 0.01;   // the protocol asks for at least 1 ms before the next request
constexpr double kAfterReset_s = 0.5;   // the core reboots (and prints its banner: skipped as garbage)
}  // namespace

void fill_full_circle(Scan& scan, const float* ranges, int beams, double range_max_m) {
  scan.beams = beams;
  scan.angle_min = 0.0;
  scan.angle_increment = 2.0 * M_PI / beams;
  scan.range_max = range_max_m;
  std::copy(ranges, ranges + beams, scan.ranges);
}

RplidarSensor::RplidarSensor(ByteStream& device, const RplidarSettings& settings) : device_(device), settings_(settings) {
  sweep_.configure(settings.bins, settings.range_max_m);
}

void RplidarSensor::request(rplidar::Command command, const std::uint8_t* payload, int n) {
  std::uint8_t bytes[8];
  const int size = rplidar::encode_request(command, payload, n, bytes, sizeof bytes);
  if (size == 0 || !device_.write(bytes, size)) ++counters_.write_failures;
}

void RplidarSensor::restart(double now_s) {
  request(rplidar::Command::kStop);
  phase_ = Phase::kStopped;
  phase_at_ = now_s;
}

// The start-up sequence, one step per call once its wait is over.
void RplidarSensor::advance(double now_s) {
  const double in_phase = now_s - phase_at_;
  switch (phase_) {
    case Phase::kStart:
      restart(now_s);
      break;
    case Phase::kStopped:
      if (in_phase < kAfterStop_s) return;
      decoder_.expect(rplidar::kHealthDescriptor);
      request(rplidar::Command::kGetHealth);
      phase_ = Phase::kHealth;
      phase_at_ = now_s;
      break;
    case Phase::kResetting:
      if (in_phase >= kAfterReset_s) restart(now_s);
      break;
    case Phase::kHealth:
      if (in_phase >= settings_.silence_s) {
        ++counters_.restarts;
        restart(now_s);
      }
      break;
    case Phase::kScanning:
      if (now_s - last_sample_at_ >= settings_.silence_s) {
        ++counters_.restarts;
        restart(now_s);
      }
      break;
  }
}

bool RplidarSensor::on_event(rplidar::Decoder::Event e, double now_s) {
  using Event = rplidar::Decoder::Event;
  if (e == Event::kHealth) {
    const rplidar::Health& h = decoder_.health();
    if (h.status >= 2) {
      ++counters_.health_errors;
      request(rplidar::Command::kReset);
      phase_ = Phase::kResetting;
      phase_at_ = now_s;
      return false;
    }
    if (h.status == 1) ++counters_.health_warnings;
    const std::uint8_t pwm[2] = {static_cast<std::uint8_t>(settings_.motor_pwm & 0xFF),
                                 static_cast<std::uint8_t>(settings_.motor_pwm >> 8)};
    request(rplidar::Command::kMotorPwm, pwm, 2);
    decoder_.expect(rplidar::kScanDescriptor);
    request(rplidar::Command::kScan);
    phase_ = Phase::kScanning;
    phase_at_ = last_sample_at_ = now_s;
    return false;
  }
  if (e != Event::kSample) return false;
  last_sample_at_ = now_s;
  if (!sweep_.add(decoder_.sample())) return false;
  ++counters_.sweeps;
  // A rotation's duration, from one completion to the next (a restart between
  // them makes it long: capped at the silence that restarts).
  if (last_sweep_at_ >= 0.0) sweep_duration_s_ = std::min(now_s - last_sweep_at_, settings_.silence_s);
  last_sweep_at_ = now_s;
  return true;
}

bool RplidarSensor::pump(double now_s, const protocol::VehicleState* /*latest: the device has its own pose*/) {
  bool sweep = false;
  std::uint8_t bytes[256];
  for (int n; (n = device_.read(bytes, sizeof bytes)) > 0;)
    for (int i = 0; i < n; ++i) sweep |= on_event(decoder_.feed(bytes[i]), now_s);
  advance(now_s);
  return sweep;
}

RplidarCounters RplidarSensor::counters() const {
  RplidarCounters c = counters_;
  c.bad_samples = decoder_.bad_samples();
  c.discarded_bytes = decoder_.discarded_bytes();
  return c;
}

}  // namespace dqp::hal
