#include <dqp/hal/serial_port.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <fcntl.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

namespace dqp::hal {

namespace {
bool speed_of(int baud, speed_t& speed) {
  struct Rate { int baud; speed_t speed; };
  static constexpr Rate kRates[] = {{9600, B9600},     {19200, B19200},   {38400, B38400},   {57600, B57600},
                                    {115200, B115200}, {230400, B230400}, {460800, B460800}, {921600, B921600}};
  for (const Rate& r : kRates)
    if (r.baud == baud) {
      speed = r.speed;
      return true;
    }
  return false;
}
}  // namespace

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

bool SerialPort::open(const char* path, int baud, char* why, int why_size) {
  speed_t speed = B115200;
  if (!speed_of(baud, speed)) {
    std::snprintf(why, static_cast<std::size_t>(why_size), "%d bit/s is not a serial rate this port sets (9600 ... 921600)", baud);
    return false;
  }
  fd_ = ::open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    std::snprintf(why, static_cast<std::size_t>(why_size), "%s: %s", path, std::strerror(errno));
    return false;
  }
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    std::snprintf(why, static_cast<std::size_t>(why_size), "%s is not a serial device: %s", path, std::strerror(errno));
    ::close(fd_);
    fd_ = -1;
    return false;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB);
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    std::snprintf(why, static_cast<std::size_t>(why_size), "%s: cannot set %d bit/s raw: %s", path, baud, std::strerror(errno));
    ::close(fd_);
    fd_ = -1;
    return false;
  }
  ::tcflush(fd_, TCIOFLUSH);
  return true;
}

int SerialPort::read(std::uint8_t* out, int capacity) {
  const ssize_t n = ::read(fd_, out, static_cast<std::size_t>(capacity));
  return n > 0 ? static_cast<int>(n) : 0;
}

bool SerialPort::write(const std::uint8_t* bytes, int n) {
  int sent = 0;
  while (sent < n) {
    const ssize_t w = ::write(fd_, bytes + sent, static_cast<std::size_t>(n - sent));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;  // a full buffer at 115200 bit/s means the device is gone
    sent += static_cast<int>(w);
  }
  return true;
}

bool SerialPort::set_dtr(bool asserted) {
  int line = TIOCM_DTR;
  return ::ioctl(fd_, asserted ? TIOCMBIS : TIOCMBIC, &line) == 0;
}

}  // namespace dqp::hal
