#include <dqp/hal/key_file.hpp>

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace dqp::hal {

namespace {

constexpr std::size_t kHexDigits = 2 * protocol::kBusKeyBytes;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The key in `text` (n bytes): 64 hex digits and at most one newline.
bool parse_key(const char* text, std::size_t n, protocol::BusKey& key) {
  if (n == kHexDigits + 1 && text[kHexDigits] == '\n') n = kHexDigits;
  if (n != kHexDigits) return false;
  for (std::size_t i = 0; i < protocol::kBusKeyBytes; ++i) {
    const int hi = hex_value(text[2 * i]), lo = hex_value(text[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    key.bytes[i] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  return true;
}

}  // namespace

bool read_key_file(const char* path, const char* option, protocol::BusKey& key, char* why, std::size_t n) {
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) {
    std::snprintf(why, n, "%s %s: %s", option, path,
                  errno == ELOOP ? "a symbolic link; give the key file itself" : std::strerror(errno));
    return false;
  }
  struct stat st {};
  char text[kHexDigits + 2];
  ssize_t got = -1;
  bool ok = false;
  if (::fstat(fd, &st) != 0) {
    std::snprintf(why, n, "%s %s: %s", option, path, std::strerror(errno));
  } else if (!S_ISREG(st.st_mode)) {
    std::snprintf(why, n, "%s %s: not a regular file", option, path);
  } else if ((st.st_mode & 077) != 0) {
    std::snprintf(why, n, "%s %s: readable or writable by group or others (mode %03o); chmod 600 it", option, path,
                  static_cast<unsigned>(st.st_mode & 0777));
  } else if ((got = ::read(fd, text, sizeof text)) < 0) {
    std::snprintf(why, n, "%s %s: %s", option, path, std::strerror(errno));
  } else if (!parse_key(text, static_cast<std::size_t>(got), key)) {
    std::snprintf(why, n, "%s %s: not a bus key (%lld bytes; a key is 64 hexadecimal digits, dqp-can keygen writes one)",
                  option, path, static_cast<long long>(st.st_size));
  } else {
    ok = true;
  }
  ::close(fd);
  std::memset(text, 0, sizeof text);
  return ok;
}

bool write_new_key_file(const char* path, char* why, std::size_t n) {
  protocol::BusKey key;
  if (::getrandom(key.bytes, sizeof key.bytes, 0) != static_cast<ssize_t>(sizeof key.bytes)) {
    std::snprintf(why, n, "cannot read the OS's random source: %s", std::strerror(errno));
    return false;
  }
  char text[kHexDigits + 1];
  for (std::size_t i = 0; i < protocol::kBusKeyBytes; ++i) std::snprintf(text + 2 * i, 3, "%02x", key.bytes[i]);
  text[kHexDigits] = '\n';
  const int fd = ::open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    std::snprintf(why, n, "%s: %s", path, errno == EEXIST ? "exists; a key is never overwritten" : std::strerror(errno));
    return false;
  }
  const bool written = ::write(fd, text, sizeof text) == static_cast<ssize_t>(sizeof text);
  const int err = errno;
  const bool closed = ::close(fd) == 0;
  std::memset(text, 0, sizeof text);
  if (!written || !closed) {
    std::snprintf(why, n, "%s: cannot write: %s", path, std::strerror(written ? errno : err));
    ::unlink(path);
    return false;
  }
  return true;
}

}  // namespace dqp::hal
