#include <dqp/hal/terminal.hpp>

#include <cerrno>
#include <cstring>

namespace dqp::hal {

namespace {

// Length of the well-formed UTF-8 sequence at s (1..4), or 0.
int utf8_length(const unsigned char* s) {
  const unsigned char c = s[0];
  int n = c >= 0xF0 && c <= 0xF4 ? 4 : c >= 0xE0 ? 3 : c >= 0xC2 && c < 0xE0 ? 2 : 0;
  if (c >= 0xF5) n = 0;
  for (int i = 1; i < n; ++i)
    if ((s[i] & 0xC0) != 0x80) return 0;
  return n;
}

}  // namespace

void print_refusal(const char* program, const char* text, const char* suffix) {
  char line[420];
  std::size_t used = 0;
  const auto* s = reinterpret_cast<const unsigned char*>(text);
  while (*s != '\0' && used + 5 < 400) {
    if (*s < 0x80) {
      line[used++] = *s < 0x20 || *s == 0x7F ? '?' : static_cast<char>(*s);
      ++s;
      continue;
    }
    const int n = utf8_length(s);
    if (n == 0) {
      line[used++] = '?';
      ++s;
      continue;
    }
    std::memcpy(line + used, s, static_cast<std::size_t>(n));
    used += static_cast<std::size_t>(n);
    s += n;
  }
  if (*s != '\0') {
    std::memcpy(line + used, "...", 3);
    used += 3;
  }
  line[used] = '\0';
  std::fprintf(stderr, "%s: %s%s\n", program, line, suffix);
}

int finish_stdout(const char* program) {
  errno = 0;
  if (std::fflush(stdout) == 0 && !std::ferror(stdout)) return 0;
  const int err = errno;
  std::fprintf(stderr, "%s: cannot write to standard output (%s)\n", program,
               err != 0 ? std::strerror(err) : "write error");
  return 2;
}

}  // namespace dqp::hal
