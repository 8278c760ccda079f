#pragma once
// SHA-256 (FIPS 180-4) and HMAC-SHA-256 (RFC 2104), the MAC of the bus's
// authenticated frames (docs/can-protocol.md). Allocation-free, no OS, no
// tables but the 64 round constants; the caller owns every byte.
//
// Contract: Sha256 hashes any number of bytes given in any number of
// update() calls; finish() writes the 32-byte digest and leaves the object
// spent (reset() starts again). HmacKey holds a key's two padded-key states,
// computed once per key, so a MAC costs only the message's blocks and one
// outer block; a key longer than the 64-byte block is hashed first (RFC 2104).
// Errors: none (every input is valid).
// Cost: one compression (64 rounds) per 64 bytes hashed: a MAC over a
// message of up to 55 bytes is 2 compressions, over 56-119 bytes 3.
// same_bytes() compares in time that depends on the length only.
#include <cstddef>
#include <cstdint>

namespace dqp::crypto {

inline constexpr std::size_t kSha256Bytes = 32;
inline constexpr std::size_t kSha256BlockBytes = 64;

class Sha256 {
 public:
  Sha256() { reset(); }
  void reset();
  void update(const std::uint8_t* data, std::size_t n);
  void finish(std::uint8_t digest[kSha256Bytes]);

 private:
  void compress(const std::uint8_t block[kSha256BlockBytes]);

  std::uint32_t state_[8];
  std::uint8_t block_[kSha256BlockBytes];
  std::size_t used_;         // bytes waiting in block_
  std::uint64_t total_;      // bytes hashed so far
};

// A key prepared for HMAC: the hash states after its inner and outer padded blocks.
struct HmacKey {
  Sha256 inner, outer;
};

void hmac_prepare(const std::uint8_t* key, std::size_t key_bytes, HmacKey& out);
// The full 32-byte MAC of `n` bytes; callers truncate (the bus carries 8).
void hmac_sha256(const HmacKey& key, const std::uint8_t* data, std::size_t n, std::uint8_t mac[kSha256Bytes]);

// True when the `n` bytes are equal; its time does not depend on where they differ.
[[nodiscard]] bool same_bytes(const std::uint8_t* a, const std::uint8_t* b, std::size_t n);

}  // namespace dqp::crypto
