// The core's HMAC-SHA-256 against OpenSSL's on random keys and messages of
// every length a bus frame's MAC covers and beyond (host only: CMakeLists).
#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <cstdint>
#include <random>
#include <vector>

#include <dqp/crypto/hmac_sha256.hpp>

namespace dqp::crypto {
namespace {

TEST(HmacAgainstOpenSsl, TenThousandRandomMessagesAgree) {
  std::mt19937_64 rng(20261222);
  std::uniform_int_distribution<int> byte(0, 255);
  int compared = 0;
  for (int k = 0; k < 10000; ++k) {
    std::vector<std::uint8_t> key(k % 7 == 0 ? 16 + k % 120 : 32), msg(k % 200);  // keys of 16-135 bytes, messages of 0-199
    for (auto& b : key) b = static_cast<std::uint8_t>(byte(rng));
    for (auto& b : msg) b = static_cast<std::uint8_t>(byte(rng));
    HmacKey prepared;
    hmac_prepare(key.data(), key.size(), prepared);
    std::uint8_t ours[kSha256Bytes], theirs[EVP_MAX_MD_SIZE];
    hmac_sha256(prepared, msg.data(), msg.size(), ours);
    unsigned int n = 0;
    ASSERT_NE(HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), msg.data(), msg.size(), theirs, &n), nullptr);
    ASSERT_EQ(n, kSha256Bytes);
    ASSERT_TRUE(same_bytes(ours, theirs, kSha256Bytes)) << "message " << k << " of " << msg.size() << " bytes";
    ++compared;
  }
  EXPECT_EQ(compared, 10000);
}

}  // namespace
}  // namespace dqp::crypto
