#pragma once
// CRC-32C (Castagnoli, reflected, init and final xor 0xFFFFFFFF): the scan
// transfer's end-to-end check over its reassembled bytes. Bitwise, no table:
// about 8 shifts per byte, a few microseconds for a 360-beam scan.
#include <cstddef>
#include <cstdint>

namespace dqp {

// Continue a CRC over `n` more bytes; start with crc32c_init() and finish with crc32c_final().
constexpr std::uint32_t crc32c_init() { return 0xFFFFFFFFu; }
constexpr std::uint32_t crc32c_update(std::uint32_t crc, const std::uint8_t* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0x82F63B78u & (0u - (crc & 1u)));
  }
  return crc;
}
constexpr std::uint32_t crc32c_final(std::uint32_t crc) { return crc ^ 0xFFFFFFFFu; }
constexpr std::uint32_t crc32c(const std::uint8_t* data, std::size_t n) {
  return crc32c_final(crc32c_update(crc32c_init(), data, n));
}

}  // namespace dqp
