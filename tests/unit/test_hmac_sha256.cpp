// The core's SHA-256 and HMAC-SHA-256 on the published vectors (FIPS 180-4's
// examples, RFC 4231's test cases), on every board.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include <dqp/crypto/hmac_sha256.hpp>

namespace dqp::crypto {
namespace {

std::vector<std::uint8_t> bytes_of_hex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (std::size_t k = 0; k + 1 < hex.size(); k += 2) out.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(k, 2), nullptr, 16)));
  return out;
}

std::vector<std::uint8_t> bytes_of(const std::string& text) { return {text.begin(), text.end()}; }

std::string hex(const std::uint8_t* p, std::size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::size_t k = 0; k < n; ++k) s += digits[p[k] >> 4], s += digits[p[k] & 15];
  return s;
}

std::string sha256_hex(const std::vector<std::uint8_t>& data) {
  Sha256 h;
  h.update(data.data(), data.size());
  std::uint8_t d[kSha256Bytes];
  h.finish(d);
  return hex(d, sizeof d);
}

std::string hmac_hex(const std::vector<std::uint8_t>& key, const std::vector<std::uint8_t>& data) {
  HmacKey k;
  hmac_prepare(key.data(), key.size(), k);
  std::uint8_t mac[kSha256Bytes];
  hmac_sha256(k, data.data(), data.size(), mac);
  return hex(mac, sizeof mac);
}

TEST(Sha256, FipsExamples) {
  EXPECT_EQ(sha256_hex(bytes_of("abc")), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex({}), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex(bytes_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(Sha256, PiecesHashAsTheWhole) {
  std::vector<std::uint8_t> data(1000);
  for (std::size_t k = 0; k < data.size(); ++k) data[k] = static_cast<std::uint8_t>(k * 7 + 3);
  Sha256 h;
  for (std::size_t at = 0, step = 1; at < data.size(); at += step, step = step % 70 + 1)
    h.update(data.data() + at, std::min(step, data.size() - at));
  std::uint8_t d[kSha256Bytes];
  h.finish(d);
  EXPECT_EQ(hex(d, sizeof d), sha256_hex(data));
}

// RFC 4231, section 4: test cases 1-4, 6 and 7 (case 5 is a truncation of its own).
TEST(HmacSha256, Rfc4231TestCases) {
  EXPECT_EQ(hmac_hex(std::vector<std::uint8_t>(20, 0x0b), bytes_of("Hi There")),
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7");
  EXPECT_EQ(hmac_hex(bytes_of("Jefe"), bytes_of("what do ya want for nothing?")),
            "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843");
  EXPECT_EQ(hmac_hex(std::vector<std::uint8_t>(20, 0xaa), std::vector<std::uint8_t>(50, 0xdd)),
            "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe");
  EXPECT_EQ(hmac_hex(bytes_of_hex("0102030405060708090a0b0c0d0e0f10111213141516171819"), std::vector<std::uint8_t>(50, 0xcd)),
            "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b");
  EXPECT_EQ(hmac_hex(std::vector<std::uint8_t>(131, 0xaa), bytes_of("Test Using Larger Than Block-Size Key - Hash Key First")),
            "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54");
  EXPECT_EQ(hmac_hex(std::vector<std::uint8_t>(131, 0xaa),
                     bytes_of("This is a test using a larger than block-size key and a larger than block-size data. The key "
                              "needs to be hashed before being used by the HMAC algorithm.")),
            "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2");
}

TEST(SameBytes, ComparesEveryByte) {
  const std::uint8_t a[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  std::uint8_t b[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_TRUE(same_bytes(a, b, 8));
  for (int k = 0; k < 8; ++k) {
    b[k] ^= 0x10;
    EXPECT_FALSE(same_bytes(a, b, 8)) << k;
    b[k] ^= 0x10;
  }
  EXPECT_TRUE(same_bytes(a, b, 0));
}

}  // namespace
}  // namespace dqp::crypto
