#pragma once
// A CAN (FD) port: send, receive with a timeout, the bus state and plain
// counters. Backends: SocketCAN (socketcan_port.hpp) on Linux, and an
// in-memory loopback pair for tests (loopback_can.hpp). Frames are the
// core's CanFrame value type; no call allocates.
#include <cstdint>

#include <dqp/protocol/can_frame.hpp>

namespace dqp::hal {

enum class [[nodiscard]] CanResult {
  kOk,
  kTimeout,     // receive: nothing within the timeout
  kWouldBlock,  // send: the transmit queue is full; the frame was not sent
  kBusOff,      // the controller is bus-off: nothing goes out until it recovers
  kDown,        // the interface went down
  kError,       // any other failure (see the port's last error)
};
const char* to_string(CanResult r);

// Error-active / warning / passive / bus-off, as error frames report them.
enum class BusState { kActive, kWarning, kPassive, kBusOff };
const char* to_string(BusState s);

struct CanStats {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_dropped = 0;    // send() that returned anything but kOk
  std::uint64_t error_frames = 0;  // error frames received from the controller
  std::uint64_t bus_off = 0;       // times the controller reported bus-off
  std::uint64_t rx_overflows = 0;  // frames the receive queue dropped because it was full
};

class CanPort {
 public:
  // Queues one frame; never blocks.
  virtual CanResult send(const CanFrame& frame) = 0;
  // The next data frame, waiting up to timeout_ns (0: only what is queued),
  // with its receive time in frame.timestamp_us. Error frames are taken into
  // the state and counters, not returned.
  virtual CanResult receive(CanFrame& frame, std::int64_t timeout_ns) = 0;
  virtual BusState state() const = 0;
  virtual const CanStats& stats() const = 0;

 protected:
  ~CanPort() = default;
};

}  // namespace dqp::hal
