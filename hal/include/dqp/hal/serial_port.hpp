#pragma once
// A serial device (a USB serial adapter's /dev/ttyUSB0, a pseudo-terminal)
// as a non-blocking byte stream: raw 8N1 at a standard bit rate, the DTR
// line under control (an RPLIDAR A1's motor runs while DTR is low).
// Allocation-free; errors as a reason in the caller's buffer.
#include <cstdint>

namespace dqp::hal {

// What a device driver reads and writes (a serial port, or a test's bytes).
class ByteStream {
 public:
  // Up to `capacity` bytes that have arrived; 0 when none; never blocks.
  [[nodiscard]] virtual int read(std::uint8_t* out, int capacity) = 0;
  // All of `n` bytes sent, or false.
  [[nodiscard]] virtual bool write(const std::uint8_t* bytes, int n) = 0;

 protected:
  ~ByteStream() = default;
};

class SerialPort final : public ByteStream {
 public:
  SerialPort() = default;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  // Opens `path` at `baud` (9600 ... 921600, the POSIX rates); false with
  // the reason in `why`.
  [[nodiscard]] bool open(const char* path, int baud, char* why, int why_size);
  int read(std::uint8_t* out, int capacity) override;
  bool write(const std::uint8_t* bytes, int n) override;
  // Sets DTR (true: asserted); false where the device has no modem lines
  // (a pseudo-terminal).
  bool set_dtr(bool asserted);
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace dqp::hal
