// The core's HMAC-SHA-256 against OpenSSL's on random keys and messages of
// every length a bus frame's MAC covers and beyond (host only: CMakeLists).
#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <cstdint>
#include <random>
#include <vector>

#include <dqp/crypto/hmac_sha256.hpp>
#include <dqp/protocol/authentication.hpp>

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

std::vector<std::uint8_t> openssl_hmac(const std::uint8_t* key, std::size_t key_bytes, const std::uint8_t* msg, std::size_t n) {
  std::uint8_t out[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EXPECT_NE(HMAC(EVP_sha256(), key, static_cast<int>(key_bytes), msg, n, out, &len), nullptr);
  return {out, out + len};
}

// The bus's construction (docs/can-protocol.md, "Authentication"), rebuilt
// from the document with OpenSSL: the direction key is HMAC-SHA-256 of the bus
// key over the direction's name; a frame's MAC is the first 8 bytes of
// HMAC-SHA-256 of that key over the identifier (4 bytes, little endian) and
// the frame's bytes before the MAC.
TEST(HmacAgainstOpenSsl, TenThousandRandomFramesCarryTheDocumentedMac) {
  std::mt19937_64 rng(1222);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_real_distribution<double> metres(-1000.0, 1000.0);
  protocol::BusKey bus;
  for (auto& b : bus.bytes) b = static_cast<std::uint8_t>(byte(rng));
  const char name[] = "dqp bus key: vehicle to node";
  const std::vector<std::uint8_t> direction =
      openssl_hmac(bus.bytes, sizeof bus.bytes, reinterpret_cast<const std::uint8_t*>(name), sizeof name - 1);
  protocol::FrameSealer sealer(bus, protocol::Direction::kVehicleToNode);
  const protocol::MessageDef& def = *protocol::find_message(protocol::kVehicleStateId);
  const std::size_t mac_at = def.signal_of(protocol::SignalRole::kMac)->start_byte;
  for (int k = 0; k < 10000; ++k) {
    protocol::VehicleState s{k * 0.02, Vec3(metres(rng), metres(rng), metres(rng) / 100), Vec3::Zero(), 0.0};
    CanFrame f;
    ASSERT_EQ(protocol::encode(s, f), Status::kOk);
    ASSERT_EQ(sealer.seal(f, 1'766'000'000LL * 1'000'000 + k * 20'000), Status::kOk);
    std::vector<std::uint8_t> input = {static_cast<std::uint8_t>(f.id), static_cast<std::uint8_t>(f.id >> 8), 0, 0};
    input.insert(input.end(), f.data, f.data + mac_at);
    const std::vector<std::uint8_t> mac = openssl_hmac(direction.data(), direction.size(), input.data(), input.size());
    ASSERT_TRUE(same_bytes(mac.data(), f.data + mac_at, protocol::kMacBytes)) << "frame " << k;
  }
}

}  // namespace
}  // namespace dqp::crypto
