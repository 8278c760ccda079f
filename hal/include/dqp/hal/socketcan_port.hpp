#pragma once
// SocketCAN backend of CanPort: one raw CAN socket bound to an interface,
// CAN FD enabled (the interface must have mtu 72), non-blocking, error frames
// on (controller state, bus-off). Linux only.
#include <cstddef>

#include <dqp/hal/can_port.hpp>

namespace dqp::hal {

class SocketCanPort final : public CanPort {
 public:
  SocketCanPort() = default;
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;
  ~SocketCanPort();

  // Opens `iface`. On failure returns false and writes one line into `why`:
  // no CAN in this kernel, no such interface, interface down, not CAN FD,
  // no permission, or the failing call with its errno text.
  [[nodiscard]] bool open(const char* iface, char* why, std::size_t why_size);
  void close();
  bool is_open() const { return fd_ >= 0; }

  CanResult send(const CanFrame& frame) override;
  CanResult receive(CanFrame& frame, std::int64_t timeout_ns) override;
  BusState state() const override { return state_; }
  const CanStats& stats() const override { return stats_; }
  // errno of the last kError, 0 if none.
  int last_errno() const { return last_errno_; }

 private:
  void take_error_frame(const CanFrame& frame);

  int fd_ = -1;
  BusState state_ = BusState::kActive;
  CanStats stats_{};
  int last_errno_ = 0;
};

}  // namespace dqp::hal
