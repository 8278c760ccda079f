#pragma once
// An RPLIDAR at the other end of a serial line, for tests of what reads one:
// it answers health and scan requests as the device does (health `health`,
// a scan descriptor; stop ends the scan) and, when asked, sends one turn of
// samples whose ranges the test chooses; `silent` makes it stop sending.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <vector>

#include <dqp/hal/rplidar.hpp>
#include <dqp/hal/serial_port.hpp>

namespace dqp::test {

class FakeRplidar final : public hal::ByteStream {
 public:
  int read(std::uint8_t* out, int capacity) override {
    const int n = std::min<int>(capacity, static_cast<int>(pending.size()));
    std::copy(pending.begin(), pending.begin() + n, out);
    pending.erase(pending.begin(), pending.begin() + n);
    return n;
  }
  bool write(const std::uint8_t* bytes, int n) override {
    if (n < 2) return false;
    requests.push_back(bytes[1]);
    std::uint8_t d[7];
    if (bytes[1] == static_cast<std::uint8_t>(hal::rplidar::Command::kGetHealth)) {
      hal::rplidar::encode_descriptor(hal::rplidar::kHealthDescriptor, d);
      pending.insert(pending.end(), d, d + 7);
      pending.insert(pending.end(), {health, 0x00, 0x00});
    } else if (bytes[1] == static_cast<std::uint8_t>(hal::rplidar::Command::kScan)) {
      hal::rplidar::encode_descriptor(hal::rplidar::kScanDescriptor, d);
      pending.insert(pending.end(), d, d + 7);
      scanning = true;
    } else if (bytes[1] == static_cast<std::uint8_t>(hal::rplidar::Command::kStop)) {
      scanning = false;
    }
    return true;
  }
  // One turn of `samples` samples, clockwise from the front, each at
  // range(angle_cw_deg) metres; nothing while not scanning or silent.
  void turn(const std::function<double(double)>& range, int samples = 360) {
    if (!scanning || silent) return;
    std::uint8_t b[5];
    for (int k = 0; k < samples; ++k) {
      const double a = 360.0 * k / samples;
      hal::rplidar::encode_sample({a, range(a), 47, k == 0}, b);
      pending.insert(pending.end(), b, b + 5);
    }
  }
  std::vector<std::uint8_t> pending;
  std::vector<std::uint8_t> requests;
  std::uint8_t health = 0;
  bool scanning = false, silent = false;
};

}  // namespace dqp::test
