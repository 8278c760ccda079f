#include <dqp/crypto/hmac_sha256.hpp>

namespace dqp::crypto {

namespace {

// FIPS 180-4, 4.2.2: the first 32 bits of the fractional parts of the cube
// roots of the first 64 primes.
constexpr std::uint32_t kRound[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

constexpr std::uint32_t rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

std::uint32_t load_be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

void store_be32(std::uint32_t v, std::uint8_t* p) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

}  // namespace

void Sha256::reset() {
  // FIPS 180-4, 5.3.3: the fractional parts of the square roots of the first 8 primes.
  constexpr std::uint32_t kInitial[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                         0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  for (int k = 0; k < 8; ++k) state_[k] = kInitial[k];
  used_ = 0;
  total_ = 0;
}

void Sha256::compress(const std::uint8_t block[kSha256BlockBytes]) {
  std::uint32_t w[64];
  for (int t = 0; t < 16; ++t) w[t] = load_be32(block + 4 * t);
  for (int t = 16; t < 64; ++t) {
    const std::uint32_t s0 = rotr(w[t - 15], 7) ^ rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
    const std::uint32_t s1 = rotr(w[t - 2], 17) ^ rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
    w[t] = w[t - 16] + s0 + w[t - 7] + s1;
  }
  std::uint32_t a = state_[0], b = state_[1], c = state_[2], d = state_[3];
  std::uint32_t e = state_[4], f = state_[5], g = state_[6], h = state_[7];
  for (int t = 0; t < 64; ++t) {
    const std::uint32_t t1 = h + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + kRound[t] + w[t];
    const std::uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
    h = g, g = f, f = e, e = d + t1, d = c, c = b, b = a, a = t1 + t2;
  }
  state_[0] += a, state_[1] += b, state_[2] += c, state_[3] += d;
  state_[4] += e, state_[5] += f, state_[6] += g, state_[7] += h;
}

void Sha256::update(const std::uint8_t* data, std::size_t n) {
  total_ += n;
  while (n > 0) {
    const std::size_t take = n < kSha256BlockBytes - used_ ? n : kSha256BlockBytes - used_;
    for (std::size_t k = 0; k < take; ++k) block_[used_ + k] = data[k];
    used_ += take, data += take, n -= take;
    if (used_ == kSha256BlockBytes) {
      compress(block_);
      used_ = 0;
    }
  }
}

void Sha256::finish(std::uint8_t digest[kSha256Bytes]) {
  // FIPS 180-4, 5.1.1: a 1 bit, zeros to 56 bytes of the block, the length in bits.
  const std::uint64_t bits = total_ * 8;
  block_[used_++] = 0x80;
  if (used_ > kSha256BlockBytes - 8) {
    while (used_ < kSha256BlockBytes) block_[used_++] = 0;
    compress(block_);
    used_ = 0;
  }
  while (used_ < kSha256BlockBytes - 8) block_[used_++] = 0;
  for (int k = 0; k < 8; ++k) block_[kSha256BlockBytes - 1 - k] = static_cast<std::uint8_t>(bits >> (8 * k));
  compress(block_);
  for (int k = 0; k < 8; ++k) store_be32(state_[k], digest + 4 * k);
}

void hmac_prepare(const std::uint8_t* key, std::size_t key_bytes, HmacKey& out) {
  std::uint8_t block[kSha256BlockBytes] = {};
  if (key_bytes > kSha256BlockBytes) {  // RFC 2104: a long key is hashed to its digest first
    Sha256 h;
    h.update(key, key_bytes);
    h.finish(block);
  } else {
    for (std::size_t k = 0; k < key_bytes; ++k) block[k] = key[k];
  }
  std::uint8_t pad[kSha256BlockBytes];
  for (std::size_t k = 0; k < kSha256BlockBytes; ++k) pad[k] = block[k] ^ 0x36;
  out.inner.reset();
  out.inner.update(pad, sizeof pad);
  for (std::size_t k = 0; k < kSha256BlockBytes; ++k) pad[k] = block[k] ^ 0x5c;
  out.outer.reset();
  out.outer.update(pad, sizeof pad);
}

void hmac_sha256(const HmacKey& key, const std::uint8_t* data, std::size_t n, std::uint8_t mac[kSha256Bytes]) {
  Sha256 inner = key.inner;
  inner.update(data, n);
  std::uint8_t inner_digest[kSha256Bytes];
  inner.finish(inner_digest);
  Sha256 outer = key.outer;
  outer.update(inner_digest, sizeof inner_digest);
  outer.finish(mac);
}

bool same_bytes(const std::uint8_t* a, const std::uint8_t* b, std::size_t n) {
  std::uint8_t differ = 0;
  for (std::size_t k = 0; k < n; ++k) differ = static_cast<std::uint8_t>(differ | (a[k] ^ b[k]));
  return differ == 0;
}

}  // namespace dqp::crypto
