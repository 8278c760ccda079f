#pragma once
// The serial protocol of SLAMTEC's RPLIDAR A-series (A1, A2, A3; the paper's
// sensor), as SLAMTEC's interface protocol document describes it: requests
// (0xA5, command[, size, payload, checksum]), response descriptors (0xA5 0x5A,
// 30-bit length and 2-bit mode, data type) and the standard scan's 5-byte
// samples, whose check bits are all the stream carries to tell a sample from
// noise. Portable (no OS): the byte stream comes from a serial port
// (serial_port.hpp) or a test; unit-tested on every board.
//
// Allocation-free; each call costs O(bytes given).
#include <cstddef>
#include <cstdint>

#include <dqp/map/scan.hpp>

namespace dqp::hal::rplidar {

enum class Command : std::uint8_t {
  kStop = 0x25,       // stop scanning; no response
  kReset = 0x40,      // reboot the core; no response (wait 2 ms or more)
  kScan = 0x20,       // start the standard scan: descriptor, then samples until kStop
  kGetInfo = 0x50,    // model, firmware, hardware, serial number
  kGetHealth = 0x52,  // good / warning / error, with an error code
  kMotorPwm = 0xF0,   // A2/A3 motor speed (payload: uint16 PWM); A1's motor runs from the adapter's DTR
};

// Writes the request for `command` into `out` (at least 3 + n bytes): 0xA5,
// the command and, with a payload, its size, the bytes and their checksum
// (the XOR of every byte before it, the 0xA5 included). Returns the bytes
// written, 0 when `capacity` is too small or n > 255.
[[nodiscard]] int encode_request(Command command, const std::uint8_t* payload, int n, std::uint8_t* out, int capacity);

// A response's descriptor: 0xA5 0x5A, then length (30 bits, little endian)
// with the send mode in the top two bits (0 single, 1 multiple), then type.
struct Descriptor {
  std::uint32_t length = 0;
  std::uint8_t mode = 0;
  std::uint8_t type = 0;
};
inline constexpr Descriptor kHealthDescriptor{3, 0, 0x06};
inline constexpr Descriptor kInfoDescriptor{20, 0, 0x04};
inline constexpr Descriptor kScanDescriptor{5, 1, 0x81};
// Writes the 7 bytes of `d` into `out`.
void encode_descriptor(const Descriptor& d, std::uint8_t out[7]);

struct Health {
  std::uint8_t status = 0;  // 0 good, 1 warning, 2 error (then reset it)
  std::uint16_t error_code = 0;
};
struct Info {
  std::uint8_t model = 0, firmware_minor = 0, firmware_major = 0, hardware = 0;
  std::uint8_t serial[16]{};
};

// One standard-scan sample. The angle is the device's: degrees clockwise
// seen from above, from its front; a distance of 0 is no measurement.
struct Sample {
  double angle_deg = 0.0;
  double distance_m = 0.0;
  std::uint8_t quality = 0;  // 0..63
  bool start = false;        // the first sample of a new rotation
};
// Writes the 5 bytes of `s` (angle in [0, 360), distance at most 16383.75
// mm): what a device sends, for the simulator's device and the tests.
void encode_sample(const Sample& s, std::uint8_t out[5]);

// Reads the device's byte stream. Expect a response before its request's
// bytes go out (expect()), then feed every byte read. Garbage is skipped: a
// descriptor is searched for byte by byte, and a 5-byte window whose check
// bits do not hold (start flag and its inverse, the constant check bit) or
// whose angle is not below 360 degrees slides by one byte.
class Decoder {
 public:
  enum class Event : std::uint8_t { kNone, kHealth, kInfo, kSample };

  // Drop what is under way and look for the descriptor of `d` (a restart).
  void expect(const Descriptor& d);
  // Takes one byte; returns what it completed (then read health(), info()
  // or sample()).
  [[nodiscard]] Event feed(std::uint8_t byte);

  const Health& health() const { return health_; }
  const Info& info() const { return info_; }
  const Sample& sample() const { return sample_; }
  bool scanning() const { return state_ == State::kSamples; }
  std::uint32_t discarded_bytes() const { return discarded_; }  // skipped while seeking a descriptor or a valid sample
  std::uint32_t bad_samples() const { return bad_samples_; }    // windows whose check bits failed

 private:
  enum class State : std::uint8_t { kIdle, kDescriptor, kPayload, kSamples };
  Event finish_payload();
  Event take_sample_window();

  State state_ = State::kIdle;
  Descriptor wanted_{};
  std::uint8_t buf_[20]{};
  int have_ = 0;
  Health health_{};
  Info info_{};
  Sample sample_{};
  std::uint32_t discarded_ = 0, bad_samples_ = 0;
};

// Turns the samples of one rotation into a Scan of `bins` uniform beams
// counter-clockwise from the vehicle's front (the device's clockwise angles
// mirrored), each the nearest return within its bin; a bin with none is a
// dropout. A rotation ends at the next sample with the start flag.
class SweepBuilder {
 public:
  // bins in [8, Scan::kMaxBeams]; range_max the device's (A1: 12 m).
  void configure(int bins, double range_max_m);
  // Adds a sample; true when it began a new rotation after a complete one
  // (at least a quarter of the bins seen), whose beams take() then gives.
  [[nodiscard]] bool add(const Sample& s);
  // The completed rotation into `scan`'s beams, ranges and range_max (its
  // stamp, origin and yaw are the caller's).
  void take(Scan& scan) const;
  int bins() const { return bins_; }

 private:
  void begin_rotation();

  int bins_ = 360;
  double range_max_ = 12.0;
  float current_[Scan::kMaxBeams]{};
  float done_[Scan::kMaxBeams]{};
  int seen_bins_ = 0;
  bool any_rotation_ = false;
};

}  // namespace dqp::hal::rplidar
