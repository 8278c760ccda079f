#pragma once
// A short text option value in fixed storage (a planner name, "on"/"off"):
// what dqp-node's options hold instead of std::string, so that its start-up
// needs no heap either. Always NUL-terminated.
#include <cstddef>
#include <cstring>

namespace dqp {

template <std::size_t N>
class FixedText {
 public:
  FixedText() = default;
  FixedText(const char* text) { (void)assign(text); }  // NOLINT: like a string literal; truncates

  // False, leaving it unchanged, when `text` does not fit.
  [[nodiscard]] bool assign(const char* text) {
    const std::size_t n = std::strlen(text);
    if (n >= N) return false;
    std::memcpy(buf_, text, n + 1);
    return true;
  }
  const char* c_str() const { return buf_; }
  bool empty() const { return buf_[0] == '\0'; }
  bool operator==(const char* text) const { return std::strcmp(buf_, text) == 0; }
  static constexpr std::size_t capacity() { return N - 1; }

 private:
  char buf_[N] = {};
};

}  // namespace dqp
