#pragma once
// PCG32 (O'Neill's XSH-RR variant): small, fast and, unlike the <random>
// distributions, bit-identical on every compiler and architecture.
// Draw at most once per expression: Vec3(rng.uniform(), rng.uniform(), 0)
// draws in an unspecified order, and GCC's differs between x86_64 and aarch64.
#include <cstdint>

namespace dqp {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0x853c49e6748fea9bULL, std::uint64_t stream = 0xda3e39cb94b95bdbULL) {
    reseed(seed, stream);
  }
  void reseed(std::uint64_t seed, std::uint64_t stream = 0xda3e39cb94b95bdbULL) {
    state_ = 0;
    inc_ = (stream << 1u) | 1u;
    next_u32();
    state_ += seed;
    next_u32();
  }
  std::uint32_t next_u32() {
    const std::uint64_t old = state_;
    state_ = old * 6364136223846793005ULL + inc_;
    const auto xorshifted = static_cast<std::uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rot = static_cast<std::uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  // Uniform in [0, 1) with 24 bits (exact in float and double): the
  // multiples of kUniformResolution.
  double uniform() { return static_cast<double>(next_u32() >> 8) * kUniformResolution; }
  static constexpr double kUniformResolution = 1.0 / 16777216.0;  // 2^-24
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n) by rejection (no modulo bias); n > 0.
  std::uint32_t below(std::uint32_t n) {
    const std::uint32_t threshold = (0u - n) % n;
    for (;;) {
      const std::uint32_t r = next_u32();
      if (r >= threshold) return r % n;
    }
  }

 private:
  std::uint64_t state_ = 0;
  std::uint64_t inc_ = 0;
};

}  // namespace dqp
