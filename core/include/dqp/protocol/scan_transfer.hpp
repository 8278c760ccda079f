#pragma once
// A LIDAR scan over CAN FD: one SCAN_META frame, then ceil(beams / 30)
// SCAN_DATA frames (messages.hpp). The META carries a CRC-32C over its own
// first 32 bytes and every range byte, so a scan reassembled from the wrong
// segments is caught end to end. The receiver takes a scan only when every
// segment arrived exactly once (in any order) and the CRC matches; otherwise
// the scan is dropped whole and counted. Ranges travel in 2 mm steps.
#include <cstddef>
#include <cstdint>

#include "dqp/protocol/messages.hpp"
#include "dqp/scan.hpp"

namespace dqp::protocol {

inline constexpr int kMaxScanDataFrames = (Scan::kMaxBeams + kBeamsPerSegment - 1) / kBeamsPerSegment;
inline constexpr int kMaxScanFrames = 1 + kMaxScanDataFrames;

// Writes the frames of `scan` (META first) into frames[0 .. count). Fails with
// kInvalidArgument when the scan has no beams or a value out of the protocol's
// range (an origin beyond 2,000 km, say), kCapacityExceeded when `capacity`
// is too small.
[[nodiscard]] Status scan_to_frames(const Scan& scan, std::uint16_t seq, CanFrame* frames, std::size_t capacity,
                                    std::size_t& count);

class ScanAssembler {
 public:
  enum class Result {
    kPending,   // frame taken, the scan is not complete yet
    kComplete,  // scan() holds a new scan
    kDropped,   // this frame showed the current scan broken: dropped whole
    kRejected,  // the frame was malformed or belongs to no scan (counted in rejected())
  };
  // Takes a SCAN_META or SCAN_DATA frame. Cost: a 32-byte copy per META, a
  // 60-byte copy per DATA, and on the last segment a CRC over the scan and the
  // conversion of its ranges.
  Result accept(const CanFrame& frame);
  // The last complete scan; valid until the next accept().
  const Scan& scan() const { return scan_; }
  std::uint32_t completed() const { return completed_; }
  // Scans that started (a META arrived) but were not taken: a segment lost,
  // repeated, inconsistent, or the CRC did not match.
  std::uint32_t dropped() const { return dropped_; }
  std::uint32_t rejected() const { return rejected_; }

 private:
  Result drop();

  bool active_ = false;
  ScanMeta meta_{};
  std::uint8_t meta_bytes_[32]{};
  std::uint8_t received_[kMaxScanDataFrames]{};
  int received_count_ = 0;
  std::uint8_t range_bytes_[kMaxScanDataFrames * kBeamsPerSegment * 2]{};
  bool have_last_ = false;
  std::uint16_t last_seq_ = 0;   // of the scan that last completed or was dropped
  Scan scan_{};
  std::uint32_t completed_ = 0, dropped_ = 0, rejected_ = 0;
};

}  // namespace dqp::protocol
