#include <dqp/hal/socketcan_port.hpp>

#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace dqp::hal {

namespace {

template <typename... Args>
bool fail(char* why, std::size_t n, const char* fmt, Args... args) {
  if (why != nullptr && n > 0) std::snprintf(why, n, fmt, args...);
  return false;
}

}  // namespace

SocketCanPort::~SocketCanPort() { close(); }

void SocketCanPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool SocketCanPort::open(const char* iface, char* why, std::size_t why_size) {
  close();
  state_ = BusState::kActive;
  stats_ = CanStats{};
  if (iface == nullptr || iface[0] == '\0' || std::strlen(iface) >= IFNAMSIZ)
    return fail(why, why_size, "CAN interface name '%s' is empty or too long", iface ? iface : "");
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    if (errno == EAFNOSUPPORT || errno == EPROTONOSUPPORT)
      return fail(why, why_size, "this kernel has no CAN support (socket(AF_CAN): %s); load can and can-raw, or run ./dqp hil, which boots a VM that has them",
                  std::strerror(errno));
    if (errno == EPERM || errno == EACCES)
      return fail(why, why_size, "no permission to open a CAN socket (%s)", std::strerror(errno));
    return fail(why, why_size, "socket(AF_CAN): %s", std::strerror(errno));
  }
  auto give_up = [&]() {
    ::close(fd);
    return false;
  };
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, iface, IFNAMSIZ - 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    fail(why, why_size, "no CAN interface '%s' (%s); create one with: ip link add dev %s type vcan", iface,
         std::strerror(errno), iface);
    return give_up();
  }
  const int index = ifr.ifr_ifindex;
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP)) {
    fail(why, why_size, "CAN interface '%s' is down; bring it up with: ip link set up %s", iface, iface);
    return give_up();
  }
  if (::ioctl(fd, SIOCGIFMTU, &ifr) == 0 && ifr.ifr_mtu != CANFD_MTU) {
    // Either fix, since the port cannot tell a virtual bus from a controller.
    fail(why, why_size,
         "CAN interface '%s' is not CAN FD (mtu %d, needs %d): a vcan takes ip link set %s mtu %d, a controller "
         "dqp-can-up %s (fd on; a classic controller cannot)",
         iface, ifr.ifr_mtu, static_cast<int>(CANFD_MTU), iface, static_cast<int>(CANFD_MTU), iface);
    return give_up();
  }
  const int on = 1;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
    fail(why, why_size, "CAN interface '%s': enabling CAN FD frames failed: %s", iface, std::strerror(errno));
    return give_up();
  }
  // Receive times (the kernel's, in microseconds: what candump logs, so a log
  // replays on the node's exact time line) and the count of frames the
  // socket's queue dropped.
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) < 0 ||
      ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0) {
    fail(why, why_size, "CAN interface '%s': enabling receive timestamps failed: %s", iface, std::strerror(errno));
    return give_up();
  }
  const can_err_mask_t errors = CAN_ERR_MASK;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors) < 0) {
    fail(why, why_size, "CAN interface '%s': enabling error frames failed: %s", iface, std::strerror(errno));
    return give_up();
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = index;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    if (errno == EPERM || errno == EACCES)
      fail(why, why_size, "no permission to bind a CAN socket to '%s' (%s)", iface, std::strerror(errno));
    else
      fail(why, why_size, "binding a CAN socket to '%s' failed: %s", iface, std::strerror(errno));
    return give_up();
  }
  fd_ = fd;
  return true;
}

CanResult SocketCanPort::send(const CanFrame& frame) {
  if (fd_ < 0) return CanResult::kError;
  if (state_ == BusState::kBusOff) {
    ++stats_.tx_dropped;
    return CanResult::kBusOff;
  }
  canfd_frame out{};
  out.can_id = frame.id & ((frame.flags & CanFrame::kExtended) ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (frame.flags & CanFrame::kExtended) out.can_id |= CAN_EFF_FLAG;
  const bool fd = frame.fd() || frame.len > CAN_MAX_DLEN;
  out.len = frame.len > CANFD_MAX_DLEN ? CANFD_MAX_DLEN : frame.len;
  if (fd && (frame.flags & CanFrame::kBitRateSwitch)) out.flags |= CANFD_BRS;
  std::memcpy(out.data, frame.data, out.len);
  const ssize_t n = ::write(fd_, &out, fd ? CANFD_MTU : CAN_MTU);
  if (n == static_cast<ssize_t>(fd ? CANFD_MTU : CAN_MTU)) {
    ++stats_.tx_frames;
    return CanResult::kOk;
  }
  ++stats_.tx_dropped;
  if (n < 0 && (errno == EAGAIN || errno == ENOBUFS)) return CanResult::kWouldBlock;
  if (n < 0 && errno == ENETDOWN) return CanResult::kDown;
  last_errno_ = n < 0 ? errno : EIO;
  return CanResult::kError;
}

void SocketCanPort::take_error_frame(const CanFrame& frame) {
  ++stats_.error_frames;
  const std::uint32_t cls = frame.id;
  if (cls & CAN_ERR_BUSOFF) {
    if (state_ != BusState::kBusOff) ++stats_.bus_off;
    state_ = BusState::kBusOff;
  }
  if (cls & CAN_ERR_RESTARTED) state_ = BusState::kActive;
  if ((cls & CAN_ERR_CRTL) && frame.len > 1) {
    const std::uint8_t c = frame.data[1];
    if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) state_ = BusState::kPassive;
    else if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) state_ = BusState::kWarning;
    else if (c & CAN_ERR_CRTL_ACTIVE) state_ = BusState::kActive;
  }
}

CanResult SocketCanPort::receive(CanFrame& frame, std::int64_t timeout_ns) {
  if (fd_ < 0) return CanResult::kError;
  for (;;) {
    canfd_frame in{};
    iovec iov{&in, sizeof in};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, 0);
    if (n == static_cast<ssize_t>(CANFD_MTU) || n == static_cast<ssize_t>(CAN_MTU)) {
      frame = CanFrame{};
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET) continue;
        if (c->cmsg_type == SO_TIMESTAMP) {
          timeval tv;
          std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
          frame.timestamp_us = static_cast<std::int64_t>(tv.tv_sec) * 1'000'000 + tv.tv_usec;
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
          std::uint32_t dropped;
          std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
          stats_.rx_overflows = dropped;  // the socket's running count
        }
      }
      frame.id = in.can_id & ((in.can_id & CAN_EFF_FLAG) ? CAN_EFF_MASK : CAN_SFF_MASK);
      frame.flags = static_cast<std::uint8_t>(((in.can_id & CAN_EFF_FLAG) ? CanFrame::kExtended : 0) |
                                              (n == static_cast<ssize_t>(CANFD_MTU) ? CanFrame::kFd : 0) |
                                              ((in.flags & CANFD_BRS) ? CanFrame::kBitRateSwitch : 0));
      frame.len = in.len > CANFD_MAX_DLEN ? CANFD_MAX_DLEN : in.len;
      std::memcpy(frame.data, in.data, frame.len);
      if (in.can_id & CAN_ERR_FLAG) {
        frame.id = in.can_id & CAN_ERR_MASK;
        frame.flags |= CanFrame::kError;
        take_error_frame(frame);
        continue;  // surfaced through state() and stats(), not as data
      }
      if (in.can_id & CAN_RTR_FLAG) continue;  // the protocol has no remote frames
      ++stats_.rx_frames;
      return CanResult::kOk;
    }
    if (n >= 0) continue;  // a short read cannot be a frame
    if (errno == ENETDOWN) return CanResult::kDown;
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      last_errno_ = errno;
      return CanResult::kError;
    }
    if (timeout_ns <= 0) return CanResult::kTimeout;
    pollfd p{fd_, POLLIN, 0};
    const int ms = static_cast<int>((timeout_ns + 999999) / 1000000);
    const int r = ::poll(&p, 1, ms);
    if (r == 0) return CanResult::kTimeout;
    if (r < 0 && errno != EINTR) {
      last_errno_ = errno;
      return CanResult::kError;
    }
    if (r < 0) return CanResult::kTimeout;  // a signal: let the caller look at its flags
    timeout_ns = 0;  // readable now; one more read, then report
  }
}

}  // namespace dqp::hal
