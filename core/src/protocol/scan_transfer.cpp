#include <dqp/protocol/scan_transfer.hpp>

#include <cmath>
#include <cstring>


namespace dqp::protocol {

namespace {

constexpr double kRangeStep = 0.002;  // m, SCAN_DATA's scale
constexpr double kMaxRange = 65535 * kRangeStep;
constexpr std::size_t kRangeBytes = kBeamsPerSegment * 2;

// A range as the wire carries it: 0 for no return, the sensor range for nothing seen.
double wire_range(float r, double range_max) {
  if (!(r > 0.0f)) return 0.0;
  const double m = std::fmin(static_cast<double>(r), range_max);
  return std::fmin(std::fmax(m, kRangeStep), kMaxRange);
}

}  // namespace

Status scan_to_frames(const Scan& scan, std::uint16_t seq, CanFrame* frames, std::size_t capacity, std::size_t& count) {
  count = 0;
  if (scan.beams < 1 || scan.beams > Scan::kMaxBeams) return Status::kInvalidArgument;
  const int segments = (scan.beams + kBeamsPerSegment - 1) / kBeamsPerSegment;
  if (capacity < static_cast<std::size_t>(segments) + 1) return Status::kCapacityExceeded;
  const double range_max = std::fmin(scan.range_max, kMaxRange);
  ScanMeta meta;
  meta.seq = seq;
  meta.segments = static_cast<std::uint8_t>(segments);
  meta.beams = static_cast<std::uint16_t>(scan.beams);
  meta.range_max = range_max;
  meta.stamp_s = scan.stamp_s;
  meta.origin = scan.origin;
  meta.yaw = std::remainder(scan.yaw, 2.0 * M_PI);
  meta.angle_min = scan.angle_min;
  meta.angle_increment = scan.angle_increment;
  Status st = encode(meta, frames[0]);
  if (st != Status::kOk) return st;
  for (int k = 0; k < segments; ++k) {
    ScanData d;
    d.seq = seq;
    d.index = static_cast<std::uint8_t>(k);
    d.count = static_cast<std::uint8_t>(segments);
    for (int i = 0; i < kBeamsPerSegment; ++i) {
      const int beam = k * kBeamsPerSegment + i;
      d.ranges[i] = beam < scan.beams ? wire_range(scan.ranges[beam], range_max) : 0.0;
    }
    st = encode(d, frames[1 + k]);
    if (st != Status::kOk) return st;
  }
  count = static_cast<std::size_t>(segments) + 1;
  return Status::kOk;
}

ScanAssembler::Result ScanAssembler::finish() {
  active_ = false;
  have_last_ = true;
  last_seq_ = meta_.seq;
  if (received_count_ == 0) {
    ++dropped_;
    return Result::kDropped;
  }
  scan_.stamp_s = meta_.stamp_s;
  scan_.origin = meta_.origin;
  scan_.yaw = meta_.yaw;
  scan_.angle_min = meta_.angle_min;
  scan_.angle_increment = meta_.angle_increment;
  scan_.range_max = meta_.range_max;
  scan_.beams = meta_.beams;
  for (int i = 0; i < meta_.beams; ++i) {
    const unsigned raw = range_bytes_[2 * i] | (range_bytes_[2 * i + 1] << 8);
    scan_.ranges[i] = static_cast<float>(raw * kRangeStep);  // a missing segment's zeros: no return
  }
  ++completed_;
  if (received_count_ < meta_.segments) {
    ++partial_;
    missing_segments_ += static_cast<std::uint32_t>(meta_.segments - received_count_);
  }
  return Result::kComplete;
}

ScanAssembler::Result ScanAssembler::accept(const CanFrame& frame) {
  if (frame.id == kScanMetaId) {
    ScanMeta m;
    const bool ok = decode(frame, m) == Status::kOk && m.beams <= Scan::kMaxBeams;
    if (!ok) ++rejected_;
    // A new META ends the scan in progress (its last segment was lost).
    const Result previous = active_ ? finish() : Result::kPending;
    if (ok) {
      active_ = true;
      meta_ = m;
      std::memset(received_, 0, sizeof received_);
      std::memset(range_bytes_, 0, sizeof range_bytes_);
      received_count_ = 0;
    }
    if (previous != Result::kPending) return previous;
    return ok ? Result::kPending : Result::kRejected;
  }
  ScanData d;
  if (frame.id != kScanDataId || decode(frame, d) != Status::kOk) {
    ++rejected_;  // a corrupt segment: its beams will be missing
    return Result::kRejected;
  }
  if (!active_ || d.seq != meta_.seq) {
    // A segment of no scan in progress: its META was lost (or it belongs to
    // a scan already handed over). One lost scan, however many segments.
    ++rejected_;
    if (have_last_ && d.seq == last_seq_) return Result::kRejected;
    // The scan in progress ends here (handed over if it has segments).
    const Result previous = active_ ? finish() : Result::kDropped;
    have_last_ = true;
    last_seq_ = d.seq;
    ++dropped_;
    return previous == Result::kComplete ? previous : Result::kDropped;
  }
  if (d.count != meta_.segments || received_[d.index]) {
    ++rejected_;  // inconsistent with its META, or a repeat
    return Result::kRejected;
  }
  received_[d.index] = 1;
  ++received_count_;
  std::memcpy(range_bytes_ + d.index * kRangeBytes, frame.data + 4, kRangeBytes);
  // Segments go out in order: after the last one, no other is coming.
  if (received_count_ < meta_.segments && d.index + 1 < meta_.segments) return Result::kPending;
  return finish();
}

}  // namespace dqp::protocol
