#include <dqp/protocol/authentication.hpp>

#include <cstring>

namespace dqp::protocol {

namespace {

constexpr std::int64_t kEpoch2015Us = 1'420'070'400LL * 1'000'000;
constexpr std::size_t kFreshnessBytes = 6;

const char* direction_name(Direction d) {
  return d == Direction::kVehicleToNode ? "dqp bus key: vehicle to node" : "dqp bus key: node to vehicle";
}

void prepare_direction_key(const BusKey& key, Direction d, crypto::HmacKey& out) {
  crypto::HmacKey bus;
  crypto::hmac_prepare(key.bytes, kBusKeyBytes, bus);
  std::uint8_t derived[crypto::kSha256Bytes];
  const char* name = direction_name(d);
  crypto::hmac_sha256(bus, reinterpret_cast<const std::uint8_t*>(name), std::strlen(name), derived);
  crypto::hmac_prepare(derived, sizeof derived, out);
}

std::size_t index_of(const MessageDef& def) { return static_cast<std::size_t>(&def - kMessages); }

std::uint64_t read_le(const std::uint8_t* p, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t b = 0; b < n; ++b) v |= static_cast<std::uint64_t>(p[b]) << (8 * b);
  return v;
}
void write_le(std::uint64_t v, std::uint8_t* p, std::size_t n) {
  for (std::size_t b = 0; b < n; ++b) p[b] = static_cast<std::uint8_t>(v >> (8 * b));
}

// The truncated MAC of a frame: over its identifier, its bytes before the
// MAC and, for a scan segment, its scan's freshness.
void frame_mac(const crypto::HmacKey& key, const MessageDef& def, const CanFrame& f, std::uint64_t scan_freshness,
               std::uint8_t out[kMacBytes]) {
  const std::size_t at = def.signal_of(SignalRole::kMac)->start_byte;
  std::uint8_t input[4 + CanFrame::kMaxData + kFreshnessBytes];
  write_le(f.id, input, 4);
  std::memcpy(input + 4, f.data, at);
  std::size_t n = 4 + at;
  if (def.signal_of(SignalRole::kFreshness) == nullptr) {
    write_le(scan_freshness, input + n, kFreshnessBytes);
    n += kFreshnessBytes;
  }
  std::uint8_t full[crypto::kSha256Bytes];
  crypto::hmac_sha256(key, input, n, full);
  std::memcpy(out, full, kMacBytes);
}

// The frame's message when it is an authenticated one of direction `d`.
const MessageDef* authenticated_of(const CanFrame& f, Direction d) {
  const MessageDef* def = find_message(f.id);
  return def != nullptr && def->authenticated() && sent_in(*def, d) ? def : nullptr;
}

// The frame's end-to-end check, as the decoder would find it.
bool check_holds(const MessageDef& def, const CanFrame& f) {
  if (f.len != def.length || (f.flags & CanFrame::kError)) return false;
  CanFrame copy = f;
  write_check(def, copy);
  return std::memcmp(copy.data, f.data, f.len) == 0;
}

}  // namespace

bool sent_in(const MessageDef& def, Direction d) {
  return std::strcmp(def.sender, d == Direction::kVehicleToNode ? "VEHICLE" : "NODE") == 0;
}

std::uint64_t freshness_ticks(std::int64_t utc_us) {
  return utc_us <= kEpoch2015Us ? 0 : static_cast<std::uint64_t>(utc_us - kEpoch2015Us) / 10;
}

FrameSealer::FrameSealer(const BusKey& key, Direction sends) : sends_(sends) { prepare_direction_key(key, sends, key_); }

Status FrameSealer::seal(CanFrame& f, std::int64_t utc_us) {
  const MessageDef* def = authenticated_of(f, sends_);
  if (def == nullptr || f.len != def->length) return Status::kInvalidArgument;
  if (const SignalDef* fresh = def->signal_of(SignalRole::kFreshness)) {
    const std::uint64_t value = stamps_[index_of(*def)].next(freshness_ticks(utc_us));
    write_le(value, f.data + fresh->start_byte, kFreshnessBytes);
    if (f.id == kScanMetaId) scan_freshness_ = value;
  }
  frame_mac(key_, *def, f, scan_freshness_, f.data + def->signal_of(SignalRole::kMac)->start_byte);
  write_check(*def, f);
  return Status::kOk;
}

FrameVerifier::FrameVerifier(const BusKey& key, Direction receives, std::int64_t start_utc_us, std::int64_t max_skew_us)
    : receives_(receives), skew_(static_cast<std::uint64_t>(max_skew_us < 0 ? 0 : max_skew_us) / 10) {
  prepare_direction_key(key, receives, key_);
  for (auto& w : windows_) w = crypto::FreshnessWindow(freshness_ticks(start_utc_us), skew_);
}

Verdict FrameVerifier::verify(const CanFrame& f) {
  const MessageDef* def = authenticated_of(f, receives_);
  if (def == nullptr) return Verdict::kNotChecked;
  if (!check_holds(*def, f)) return Verdict::kMalformed;
  const SignalDef* fresh = def->signal_of(SignalRole::kFreshness);
  const std::uint16_t seq = static_cast<std::uint16_t>(read_le(f.data, 2));  // both scan messages begin with it
  if (fresh == nullptr && !(have_scan_ && seq == scan_seq_)) return Verdict::kNoScanMeta;
  std::uint8_t expected[kMacBytes];
  frame_mac(key_, *def, f, scan_freshness_, expected);
  if (!crypto::same_bytes(expected, f.data + def->signal_of(SignalRole::kMac)->start_byte, kMacBytes)) return Verdict::kForged;
  if (fresh == nullptr) return Verdict::kAuthentic;  // a segment: as fresh as its META
  const std::uint64_t value = read_le(f.data + fresh->start_byte, kFreshnessBytes);
  crypto::FreshnessWindow& window = windows_[index_of(*def)];
  switch (window.check(value, freshness_ticks(f.timestamp_us))) {
    case crypto::Freshness::kFresh: break;
    case crypto::Freshness::kReplayed: return Verdict::kReplayed;
    case crypto::Freshness::kBeforeStart: return Verdict::kBeforeStart;
    case crypto::Freshness::kFromTheFuture: return Verdict::kFromTheFuture;
  }
  window.accept(value);
  if (f.id == kScanMetaId) {
    have_scan_ = true;
    scan_seq_ = seq;
    scan_freshness_ = value;
  }
  return Verdict::kAuthentic;
}

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kAuthentic: return "authentic";
    case Verdict::kNotChecked: return "not authenticated (status or another direction's)";
    case Verdict::kMalformed: return "malformed";
    case Verdict::kForged: return "forged (MAC does not verify)";
    case Verdict::kNoScanMeta: return "segment of a scan without an authentic SCAN_META";
    case Verdict::kReplayed: return "replayed (not newer than the last taken)";
    case Verdict::kBeforeStart: return "stale (older than the receiver's start)";
    case Verdict::kFromTheFuture: return "from the future (beyond the clock skew)";
  }
  return "unknown";
}

}  // namespace dqp::protocol
