// libFuzzer target: the node's own RPLIDAR as a broken or hostile device
// talks: any bytes, in any chunks, at any times, against the start-up and
// restart sequence (RplidarSensor) and the decoder in each of its modes.
// Any crash, sanitizer report, or a sample or sweep out of the protocol's
// range is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <dqp/hal/rplidar.hpp>
#include <dqp/hal/rplidar_sensor.hpp>
#include "fuzz_input.hpp"

namespace {

using namespace dqp;

// The device: its bytes are the fuzz input, served in chunks of the input's
// choosing; what the sensor writes goes nowhere.
class InputDevice final : public hal::ByteStream {
 public:
  explicit InputDevice(fuzz::Input& in) : in_(in) {}
  int read(std::uint8_t* out, int capacity) override {
    int n = in_.byte() % 64;
    if (n > capacity) n = capacity;
    for (int i = 0; i < n && !in_.empty(); ++i) out[i] = in_.byte();
    return in_.empty() ? 0 : n;
  }
  bool write(const std::uint8_t*, int) override { return in_.byte() != 0xFF; }

 private:
  fuzz::Input& in_;
};

void check_sample(const hal::rplidar::Sample& s) {
  if (!(s.angle_deg >= 0.0 && s.angle_deg < 360.0)) fuzz::broken("fuzz_rplidar", "a sample's angle outside [0, 360)");
  if (!(s.distance_m >= 0.0 && s.distance_m <= 16.4)) fuzz::broken("fuzz_rplidar", "a sample's distance outside the protocol's 0..16.38 m");
  if (s.quality > 63) fuzz::broken("fuzz_rplidar", "a quality above 63");
}

void check_sweep(const Scan& scan, int bins, double range_max) {
  if (scan.beams != bins) fuzz::broken("fuzz_rplidar", "a sweep with another beam count than its bins");
  for (int i = 0; i < scan.beams; ++i)
    if (!(scan.ranges[i] >= 0.0f && scan.ranges[i] <= range_max)) fuzz::broken("fuzz_rplidar", "a range outside 0..range_max");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Scan scan;
  fuzz::Input in(data, size);
  if (in.byte() % 2 == 0) {
    // The decoder alone, expecting one response.
    const hal::rplidar::Descriptor kinds[] = {hal::rplidar::kHealthDescriptor, hal::rplidar::kInfoDescriptor,
                                              hal::rplidar::kScanDescriptor};
    hal::rplidar::Decoder decoder;
    decoder.expect(in.pick(kinds));
    hal::rplidar::SweepBuilder sweep;
    const int bins = 8 + in.byte() * 8;
    sweep.configure(bins, 12.0);
    while (!in.empty()) {
      if (decoder.feed(in.byte()) != hal::rplidar::Decoder::Event::kSample) continue;
      check_sample(decoder.sample());
      if (sweep.add(decoder.sample())) {
        sweep.take(scan);
        check_sweep(scan, sweep.bins(), 12.0);
      }
    }
    return 0;
  }
  // The sensor driving a device that says anything, polled at times that
  // step forward by 0 to 2.55 s.
  InputDevice device(in);
  hal::RplidarSettings settings;
  settings.bins = 1 + in.byte() * 9;
  hal::RplidarSensor sensor(device, settings);
  double t = 0.0;
  for (int step = 0; step < 4096 && !in.empty(); ++step) {
    t += in.byte() * 0.01;
    if (sensor.pump(t, nullptr)) {
      sensor.take(scan);
      check_sweep(scan, scan.beams, settings.range_max_m);
    }
  }
  return 0;
}
