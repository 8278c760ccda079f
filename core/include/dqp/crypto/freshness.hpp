#pragma once
// Freshness of authenticated frames: what makes a recorded frame worthless
// to replay. Each sender stamps every frame of a stream (one message, one
// direction) with a 48-bit freshness value, its clock in 10 us ticks, made
// strictly increasing (FreshnessStamp); the MAC covers it, so it cannot be
// changed. The receiver keeps, per stream, the last value it accepted
// (FreshnessWindow) and takes a frame only if its value is newer, not from
// further ahead of its own clock than the allowed skew, and (the first frame
// after the receiver started) no older than its start minus that skew.
//
// What this refuses: a replay of a frame already seen (its value is not
// newer); after the receiver restarts, a replay of frames sent before the
// restart by more than the skew. What it needs: sender and receiver clocks
// within the skew of each other (a time base both sides share, for example
// the vehicle's GNSS time or NTP). Failure cases, both failing safe (frames
// refused, the node holds): a sender whose clock jumps back (its frames are
// refused until the clock passes the last accepted value; within one run
// the stamp does not go back), clocks further apart than the skew.
//
// Contract: values are 48-bit (larger ones are refused as from the future;
// 2^48 ticks of 10 us is 89 years). check() changes nothing; accept() only
// after the frame's MAC verified, so a forged frame cannot move the window.
// Cost: a few comparisons. No allocation, no OS.
#include <cstdint>

namespace dqp::crypto {

inline constexpr std::uint64_t kFreshnessMax = (std::uint64_t{1} << 48) - 1;
inline constexpr double kFreshnessTickS = 10e-6;

enum class Freshness : std::uint8_t {
  kFresh,          // newer than the last accepted, within the skew
  kReplayed,       // not newer than the last accepted
  kBeforeStart,    // the first frame of the stream, older than the receiver's start minus the skew
  kFromTheFuture,  // further ahead of the receiver's clock than the skew, or not 48-bit
};

class FreshnessWindow {
 public:
  // `start`: the receiver's clock when it started (ticks); `max_skew`: how
  // far apart the two clocks may be (ticks).
  FreshnessWindow(std::uint64_t start, std::uint64_t max_skew) : start_(start), skew_(max_skew) {}
  FreshnessWindow() : FreshnessWindow(0, 0) {}

  [[nodiscard]] Freshness check(std::uint64_t value, std::uint64_t now) const {
    if (value > kFreshnessMax || value > now + skew_) return Freshness::kFromTheFuture;
    if (has_last_) return value > last_ ? Freshness::kFresh : Freshness::kReplayed;
    return value + skew_ >= start_ ? Freshness::kFresh : Freshness::kBeforeStart;
  }
  void accept(std::uint64_t value) {
    last_ = value;
    has_last_ = true;
  }

 private:
  std::uint64_t start_, skew_;
  std::uint64_t last_ = 0;
  bool has_last_ = false;
};

// The sender's side: its clock, made strictly increasing per stream.
class FreshnessStamp {
 public:
  std::uint64_t next(std::uint64_t now) {
    last_ = now > last_ ? now : last_ + 1;
    return last_;
  }

 private:
  std::uint64_t last_ = 0;
};

}  // namespace dqp::crypto
