#pragma once
// Authenticated frames: only who holds the key commands the aircraft
// (docs/can-protocol.md, "Authentication").
//
// Every message a receiver acts on (MessageDef::authenticated()) carries a
// freshness value and a MAC: HMAC-SHA-256 of its direction's key over the
// identifier (4 bytes, little endian) and every byte before the MAC, values
// and freshness included, truncated to its first 8 bytes. A SCAN_DATA
// segment carries no freshness of its own: its MAC also covers its scan's
// SCAN_META freshness, so a segment is authentic only within the scan it was
// sent in, and a lost segment still costs only its beams. The frame's CRC-32C
// comes after the MAC and covers it (corruption is told apart from forgery).
//
// Keys: one 32-byte bus key; each direction signs with its own key, derived
// from it (HMAC-SHA-256 of the bus key over the direction's name), so a frame
// of one direction is never authentic in the other.
//
// Freshness: the sender's UTC in 10 us ticks since 2015-01-01 (MAVLink 2's
// epoch and unit), strictly increasing per message (crypto::FreshnessStamp);
// the receiver keeps one window per message (crypto::FreshnessWindow) against
// its own UTC, the frame's receive time. See freshness.hpp for what it
// refuses and its failure cases.
//
// Contract: no allocation, no OS; the caller owns every object. Cost per
// frame: sealing or verifying one MAC is 2 SHA-256 compressions (3 for the
// scan messages, whose MAC inputs are 56 and 62 bytes), and the frame's CRC.
#include <cstdint>

#include <dqp/crypto/freshness.hpp>
#include <dqp/crypto/hmac_sha256.hpp>
#include <dqp/protocol/messages.hpp>
#include <dqp/status.hpp>

namespace dqp::protocol {

inline constexpr std::size_t kBusKeyBytes = 32;
inline constexpr std::size_t kMacBytes = 8;

struct BusKey {
  std::uint8_t bytes[kBusKeyBytes]{};
};

// Who sends: the direction a sealer signs and a verifier checks.
enum class Direction : std::uint8_t { kVehicleToNode, kNodeToVehicle };
// True when `def` is sent in direction `d` (its sender is the vehicle or the node).
bool sent_in(const MessageDef& def, Direction d);

// UTC microseconds as freshness ticks (10 us since 2015-01-01 00:00 UTC; 0 before it).
std::uint64_t freshness_ticks(std::int64_t utc_us);

// The sending side of one direction.
class FrameSealer {
 public:
  FrameSealer(const BusKey& key, Direction sends);
  // Writes the freshness value (UTC `utc_us`, made strictly increasing per
  // message), the MAC and then the check into an encoded frame.
  // kInvalidArgument for a frame of no authenticated message of this
  // direction (it is left as it was).
  [[nodiscard]] Status seal(CanFrame& frame, std::int64_t utc_us);

 private:
  Direction sends_;
  crypto::HmacKey key_;
  crypto::FreshnessStamp stamps_[kMessageCount];
  std::uint64_t scan_freshness_ = 0;  // of the last SCAN_META sealed
};

enum class Verdict : std::uint8_t {
  kAuthentic,       // the MAC verifies and the frame is fresh: act on it
  kNotChecked,      // no authenticated message of this direction (another direction's, the status, unknown)
  kMalformed,       // wrong length or check: corrupt, not forged (the decoder refuses it)
  kForged,          // the MAC does not verify (forged, unsigned, or signed with another key)
  kNoScanMeta,      // a segment of a scan whose SCAN_META was not authentic: it cannot be checked
  kReplayed,        // authentic, not newer than the last frame of its message taken
  kBeforeStart,     // authentic, the first of its message, older than the receiver's start
  kFromTheFuture,   // authentic, further ahead of the receiver's clock than the skew
};
const char* to_string(Verdict v);
// A verdict that refuses the frame as stale (authentic but not fresh).
constexpr bool stale(Verdict v) {
  return v == Verdict::kReplayed || v == Verdict::kBeforeStart || v == Verdict::kFromTheFuture;
}

// The receiving side of one direction.
class FrameVerifier {
 public:
  // `start_utc_us`: when the receiver started; `max_skew_us`: how far apart
  // the two sides' clocks may be (also the age a frame sent before the
  // receiver started may have and still be taken).
  FrameVerifier(const BusKey& key, Direction receives, std::int64_t start_utc_us, std::int64_t max_skew_us);
  // Checks a received frame against its receive time (frame.timestamp_us,
  // UTC). Only an authentic frame moves its message's freshness window; the
  // MAC is compared in constant time.
  [[nodiscard]] Verdict verify(const CanFrame& frame);

 private:
  Direction receives_;
  crypto::HmacKey key_;
  std::uint64_t skew_;
  crypto::FreshnessWindow windows_[kMessageCount];
  bool have_scan_ = false;
  std::uint16_t scan_seq_ = 0;
  std::uint64_t scan_freshness_ = 0;  // of the last authentic SCAN_META
};

}  // namespace dqp::protocol
