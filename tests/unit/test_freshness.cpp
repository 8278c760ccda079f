// The freshness window of authenticated streams: its edges, a restart of
// either side, values at the end of the 48-bit range.
#include <gtest/gtest.h>

#include <dqp/crypto/freshness.hpp>

namespace dqp::crypto {
namespace {

constexpr std::uint64_t kSecond = 100000;  // 10 us ticks
constexpr std::uint64_t kSkew = kSecond / 2;

TEST(Freshness, TakesNewerValuesOnlyOnce) {
  const std::uint64_t now = 1000 * kSecond;
  FreshnessWindow w(now, kSkew);
  ASSERT_EQ(w.check(now, now), Freshness::kFresh);
  w.accept(now);
  EXPECT_EQ(w.check(now, now), Freshness::kReplayed);      // the same frame again
  EXPECT_EQ(w.check(now - 1, now), Freshness::kReplayed);  // an older one
  EXPECT_EQ(w.check(now + 1, now), Freshness::kFresh);
}

TEST(Freshness, TheSkewBoundsBothEdges) {
  const std::uint64_t start = 1000 * kSecond;
  const FreshnessWindow w(start, kSkew);
  EXPECT_EQ(w.check(start - kSkew, start), Freshness::kFresh);  // the oldest first frame taken
  EXPECT_EQ(w.check(start - kSkew - 1, start), Freshness::kBeforeStart);
  EXPECT_EQ(w.check(start + kSkew, start), Freshness::kFresh);  // the furthest ahead taken
  EXPECT_EQ(w.check(start + kSkew + 1, start), Freshness::kFromTheFuture);
}

TEST(Freshness, AReplayFromBeforeAReceiverRestartIsRefused) {
  FreshnessWindow before(100 * kSecond, kSkew);
  const std::uint64_t recorded = 150 * kSecond;  // a frame captured while the receiver ran
  ASSERT_EQ(before.check(recorded, recorded), Freshness::kFresh);
  before.accept(recorded);
  const std::uint64_t restart = 160 * kSecond;  // the receiver restarts, its window empty
  const FreshnessWindow after(restart, kSkew);
  EXPECT_EQ(after.check(recorded, restart + kSecond), Freshness::kBeforeStart);
  EXPECT_EQ(after.check(restart + kSecond, restart + kSecond), Freshness::kFresh);  // the sender's live frames
}

TEST(Freshness, ASenderRestartKeepsItsClockAndItsFramesAreTaken) {
  FreshnessWindow w(100 * kSecond, kSkew);
  FreshnessStamp first_run;
  const std::uint64_t sent = first_run.next(120 * kSecond);
  w.accept(sent);
  FreshnessStamp second_run;  // restarted: no memory, the clock went on
  const std::uint64_t again = second_run.next(125 * kSecond);
  EXPECT_EQ(w.check(again, 125 * kSecond), Freshness::kFresh);
  EXPECT_EQ(w.check(sent, 125 * kSecond), Freshness::kReplayed);  // the first run's frame, replayed
}

TEST(Freshness, TheStampNeverGoesBackOrRepeats) {
  FreshnessStamp s;
  EXPECT_EQ(s.next(500), 500u);
  EXPECT_EQ(s.next(500), 501u);  // two frames in one tick
  EXPECT_EQ(s.next(100), 502u);  // the clock stepped back
  EXPECT_EQ(s.next(900), 900u);
}

TEST(Freshness, ValuesBeyondFortyEightBitsAreRefusedWithoutOverflow) {
  const std::uint64_t now = kFreshnessMax - 10;
  FreshnessWindow w(now, kSkew);  // now + skew passes 2^48: no wrap in the comparison
  EXPECT_EQ(w.check(kFreshnessMax, now), Freshness::kFresh);
  EXPECT_EQ(w.check(kFreshnessMax + 1, now), Freshness::kFromTheFuture);
  w.accept(kFreshnessMax);
  EXPECT_EQ(w.check(0, now), Freshness::kReplayed);  // a value that "wrapped" is old, not new
}

}  // namespace
}  // namespace dqp::crypto
