#include <dqp/sim/rplidar_device.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <dqp/hal/rplidar.hpp>
#include <dqp/host/input_error.hpp>

namespace dqp::sim {

namespace rp = hal::rplidar;

RplidarDevice::RplidarDevice(const std::string& link, const LidarParams& params, RayCaster& world)
    : link_(link), params_(params), world_(world), rng_(params.seed, 0x5eed1da7ULL) {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0)
    throw host::InputError(std::string("--rplidar-pty: cannot open a pseudo-terminal: ") + std::strerror(errno));
  const char* device = ::ptsname(master_);
  // The device side raw, as a serial line is: no echo, no line discipline.
  const int slave = ::open(device, O_RDWR | O_NOCTTY);
  termios tio{};
  if (slave < 0 || ::tcgetattr(slave, &tio) != 0)
    throw host::InputError(std::string("--rplidar-pty: ") + device + ": " + std::strerror(errno));
  ::cfmakeraw(&tio);
  ::tcsetattr(slave, TCSANOW, &tio);
  ::close(slave);
  // A stale link of an earlier run goes; anything else at the path stays.
  struct stat st {};
  if (::lstat(link_.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) throw host::InputError("--rplidar-pty " + link_ + ": exists and is not a symbolic link");
    ::unlink(link_.c_str());
  }
  if (::symlink(device, link_.c_str()) != 0)
    throw host::InputError("--rplidar-pty " + link_ + ": cannot link it to " + device + ": " + std::strerror(errno));
}

RplidarDevice::~RplidarDevice() {
  ::unlink(link_.c_str());
  if (master_ >= 0) ::close(master_);
}

void RplidarDevice::send(const std::uint8_t* bytes, int n) {
  // A node that is not reading yet (or gone) loses what the pty cannot hold,
  // as a serial line would.
  while (n > 0) {
    const ssize_t w = ::write(master_, bytes, static_cast<std::size_t>(n));
    if (w <= 0) return;
    bytes += w;
    n -= static_cast<int>(w);
  }
}

// The requests: 0xA5, command, and for a command with a payload its size,
// bytes and checksum (read and dropped: only the motor command has one).
void RplidarDevice::answer(double t) {
  std::uint8_t b;
  while (::read(master_, &b, 1) == 1) {
    if (request_have_ == 0 && b != 0xA5) continue;
    request_[request_have_++] = b;
    if (request_have_ < 2) continue;
    const auto command = static_cast<rp::Command>(request_[1]);
    if (command == rp::Command::kMotorPwm) {
      if (request_have_ < 3 || request_have_ < 4 + request_[2]) continue;
    }
    request_have_ = 0;
    ++requests_;
    std::uint8_t d[7];
    switch (command) {
      case rp::Command::kGetHealth: {
        rp::encode_descriptor(rp::kHealthDescriptor, d);
        const std::uint8_t healthy[3] = {0, 0, 0};
        send(d, 7);
        send(healthy, 3);
        break;
      }
      case rp::Command::kScan:
        rp::encode_descriptor(rp::kScanDescriptor, d);
        send(d, 7);
        scanning_ = true;
        scan_start_t_ = t;
        next_sample_ = 0;
        break;
      case rp::Command::kStop:
      case rp::Command::kReset:
        scanning_ = false;
        break;
      default:
        break;
    }
  }
}

void RplidarDevice::step(double t, const Vec3& position, double yaw) {
  answer(t);
  if (!scanning_) return;
  world_.set_time(t);
  const int per_rotation = params_.beams;
  const double sample_period = 1.0 / (params_.rate_hz * per_rotation);
  const long due = static_cast<long>(std::floor((t - scan_start_t_) / sample_period));
  std::uint8_t bytes[5 * 64];
  int held = 0;
  for (; next_sample_ <= due; ++next_sample_) {
    const int k = static_cast<int>(next_sample_ % per_rotation);
    rp::Sample s;
    s.angle_deg = 360.0 * k / per_rotation;
    s.start = k == 0;
    s.quality = 47;
    const double dropout_draw = rng_.uniform();
    const double noise = std::sqrt(-2.0 * std::log(std::max(rng_.uniform(), 1e-12))) * std::cos(2.0 * M_PI * rng_.uniform());
    const double d = world_.cast(position.x(), position.y(), yaw - s.angle_deg * M_PI / 180.0, params_.range_max);
    s.distance_m = dropout_draw < params_.dropout || d >= params_.range_max ? 0.0 : std::max(0.0, d + params_.noise_sigma * noise);
    rp::encode_sample(s, bytes + held);
    held += 5;
    ++samples_;
    if (held == sizeof bytes) {
      send(bytes, held);
      held = 0;
    }
  }
  send(bytes, held);
}

}  // namespace dqp::sim
