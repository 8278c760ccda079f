#pragma once
// Reading a fuzz input as a stream of typed values: every read succeeds (past
// the end it yields zeros), so a target turns any bytes into a test case.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace dqp::fuzz {

class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool empty() const { return at_ >= size_; }
  std::size_t left() const { return at_ < size_ ? size_ - at_ : 0; }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  template <class T>
  T raw() {  // any bit pattern: NaN, infinities, denormals, negative zero
    T v{};
    unsigned char b[sizeof(T)] = {};
    for (auto& c : b) c = byte();
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  // One of `n` values, chosen by the next byte.
  template <class T, std::size_t N>
  T pick(const T (&values)[N]) {
    return values[byte() % N];
  }
  // A value that is mostly ordinary, sometimes raw bits: ordinary values get
  // past the first checks, raw ones test them.
  double number(double lo, double hi) {
    const std::uint8_t mode = byte();
    if (mode < 32) return raw<double>();
    return lo + (hi - lo) * (raw<std::uint16_t>() / 65535.0);
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

[[noreturn]] inline void broken(const char* target, const char* what) {
  std::fprintf(stderr, "%s: invariant broken: %s\n", target, what);
  std::abort();
}

}  // namespace dqp::fuzz
