#pragma once
// A CAN (FD) frame as a small value type: identifier, flags, length and a
// fixed 64-byte payload, so frames live in arrays and queues without the heap.
#include <cstdint>

namespace dqp {

struct CanFrame {
  static constexpr std::uint8_t kMaxData = 64;
  // Flags.
  static constexpr std::uint8_t kExtended = 1;  // 29-bit identifier
  static constexpr std::uint8_t kFd = 2;        // CAN FD frame (up to 64 bytes)
  static constexpr std::uint8_t kBitRateSwitch = 4;
  static constexpr std::uint8_t kError = 8;     // an error frame reported by the controller

  std::uint32_t id = 0;
  std::uint8_t flags = 0;
  std::uint8_t len = 0;
  std::uint8_t data[kMaxData]{};
  // When the frame was received, UTC microseconds, as the port stamped it
  // (SocketCAN: the kernel's receive time, the one candump logs); 0 on frames
  // being sent.
  std::int64_t timestamp_us = 0;

  bool fd() const { return (flags & kFd) != 0; }
};

// The lengths a CAN FD frame can carry (its DLC codes): 0..8, 12, 16, 20, 24, 32, 48, 64.
constexpr bool valid_fd_length(unsigned len) {
  return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 || len == 64;
}

}  // namespace dqp
