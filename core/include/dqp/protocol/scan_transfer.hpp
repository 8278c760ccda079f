#pragma once
// A LIDAR scan over CAN FD: one SCAN_META frame, then ceil(beams / 24)
// SCAN_DATA frames (messages.hpp), sent in order. Every frame carries its own
// end-to-end CRC (and MAC) and the scan's sequence number, so each one is
// checked on its own: a lost or corrupt segment costs its 24 beams (they
// arrive as "no return", which the map skips), not the scan. On a bus that
// loses 10 % of its frames a 16-frame scan would otherwise arrive whole one
// time in five. A
// scan is handed over when its last segment arrives (or, if that one is lost,
// when the next scan's META does); without its META a scan is dropped. Ranges
// travel in 2 mm steps.
#include <cstddef>
#include <cstdint>

#include <dqp/protocol/messages.hpp>
#include <dqp/map/scan.hpp>

namespace dqp::protocol {

inline constexpr int kMaxScanDataFrames = (Scan::kMaxBeams + kBeamsPerSegment - 1) / kBeamsPerSegment;
inline constexpr int kMaxScanFrames = 1 + kMaxScanDataFrames;
static_assert(kMaxScanDataFrames <= kMaxScanSegments, "the board's max_scan_beams is more than one scan transfer carries");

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
    kComplete,  // scan() holds a scan (maybe with segments missing: partial())
    kDropped,   // a scan was lost: its META never arrived, or none of its segments
                // (kComplete wins when the same frame also ends a scan with segments)
    kRejected,  // the frame was malformed, a repeat, or belongs to no scan (counted in rejected())
  };
  // Takes a SCAN_META or SCAN_DATA frame. Cost: the frame's CRC, a 56-byte
  // copy per DATA, and when a scan is handed over the conversion of its ranges.
  Result accept(const CanFrame& frame);
  // The scan last handed over; valid until the next accept().
  const Scan& scan() const { return scan_; }
  // Scans handed over, and of them those with segments missing.
  std::uint32_t completed() const { return completed_; }
  std::uint32_t partial() const { return partial_; }
  // Segments of handed-over scans that never arrived (their beams read "no return").
  std::uint32_t missing_segments() const { return missing_segments_; }
  // Scans lost whole (no META, or no segment).
  std::uint32_t dropped() const { return dropped_; }
  std::uint32_t rejected() const { return rejected_; }

 private:
  Result finish();  // hand over the scan in progress, or count it dropped

  bool active_ = false;
  ScanMeta meta_{};
  std::uint8_t received_[kMaxScanDataFrames]{};
  int received_count_ = 0;
  std::uint8_t range_bytes_[kMaxScanDataFrames * kBeamsPerSegment * 2]{};
  bool have_last_ = false;
  std::uint16_t last_seq_ = 0;   // of the scan that last completed or was dropped
  Scan scan_{};
  std::uint32_t completed_ = 0, partial_ = 0, missing_segments_ = 0, dropped_ = 0, rejected_ = 0;
};

}  // namespace dqp::protocol
