// Authenticated frames (protocol/authentication.hpp): what a receiver takes
// and what it refuses, and why.
#include <gtest/gtest.h>

#include <memory>

#include <dqp/protocol/authentication.hpp>
#include <dqp/protocol/scan_transfer.hpp>

namespace dqp::protocol {
namespace {

constexpr std::int64_t kT0 = 1'766'000'000LL * 1'000'000;  // a UTC time in December 2025, us
constexpr std::int64_t kSkew = 100'000;                     // us

BusKey key_of(std::uint8_t seed) {
  BusKey k;
  for (std::size_t i = 0; i < kBusKeyBytes; ++i) k.bytes[i] = static_cast<std::uint8_t>(seed * 31 + i);
  return k;
}

CanFrame state_frame(double x) {
  CanFrame f;
  EXPECT_EQ(encode(VehicleState{1.0, Vec3(x, 2, 3), Vec3::Zero(), 0.0}, f), Status::kOk);
  return f;
}

CanFrame received(CanFrame f, std::int64_t at_us) {
  f.timestamp_us = at_us;
  return f;
}

struct Bus {
  FrameSealer vehicle{key_of(1), Direction::kVehicleToNode};
  FrameVerifier node{key_of(1), Direction::kVehicleToNode, kT0, kSkew};

  CanFrame sealed(CanFrame f, std::int64_t at_us) {
    EXPECT_EQ(vehicle.seal(f, at_us), Status::kOk);
    return received(f, at_us);
  }
};

TEST(Authentication, EveryMessageAnyoneActsOnIsAuthenticatedButTheStatus) {
  for (const MessageDef& d : kMessages) {
    EXPECT_EQ(d.authenticated(), d.id != kPlannerStatusId) << d.name;
    EXPECT_EQ(d.signal_of(SignalRole::kFreshness) != nullptr, d.authenticated() && d.id != kScanDataId) << d.name;
    // The check comes last and covers the MAC: corruption is told apart from forgery.
    const SignalDef* c = d.signal_of(SignalRole::kChecksum);
    ASSERT_NE(c, nullptr) << d.name;
    EXPECT_EQ(c->start_byte + 4, d.length) << d.name;
    // The MAC right before it: every other byte is under the MAC.
    if (const SignalDef* m = d.signal_of(SignalRole::kMac)) EXPECT_EQ(m->start_byte + kMacBytes, c->start_byte) << d.name;
  }
}

TEST(Authentication, ASealedFrameIsAuthenticAndStillDecodes) {
  Bus bus;
  const CanFrame f = bus.sealed(state_frame(5.0), kT0 + 1000);
  EXPECT_EQ(bus.node.verify(f), Verdict::kAuthentic);
  VehicleState s;
  ASSERT_EQ(decode(f, s), Status::kOk);
  EXPECT_NEAR(s.position.x(), 5.0, 1e-9);
}

TEST(Authentication, AnyChangedBitIsForgedAndADamagedCheckIsMalformed) {
  Bus bus;
  const CanFrame f = bus.sealed(state_frame(5.0), kT0 + 1000);
  const MessageDef& d = *find_message(f.id);
  const int check_at = d.signal_of(SignalRole::kChecksum)->start_byte;
  for (int bit = 0; bit < 8 * check_at; ++bit) {
    FrameVerifier fresh(key_of(1), Direction::kVehicleToNode, kT0, kSkew);
    CanFrame g = f;
    g.data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    write_check(d, g);  // a forger computes the CRC: only the MAC stops it
    EXPECT_EQ(fresh.verify(g), Verdict::kForged) << "bit " << bit;
  }
  CanFrame damaged = f;
  damaged.data[check_at] ^= 1;
  EXPECT_EQ(bus.node.verify(damaged), Verdict::kMalformed);
  CanFrame shorter = f;
  shorter.len = 32;
  EXPECT_EQ(bus.node.verify(shorter), Verdict::kMalformed);
}

TEST(Authentication, AnotherKeyOrNoMacIsForged) {
  Bus bus;
  FrameSealer rogue(key_of(2), Direction::kVehicleToNode);
  CanFrame f = state_frame(1.0);
  ASSERT_EQ(rogue.seal(f, kT0 + 10), Status::kOk);
  EXPECT_EQ(bus.node.verify(received(f, kT0 + 10)), Verdict::kForged);
  EXPECT_EQ(bus.node.verify(received(state_frame(1.0), kT0 + 20)), Verdict::kForged);  // unsigned (zeros)
  // The forgeries moved nothing: the next authentic frame is taken.
  EXPECT_EQ(bus.node.verify(bus.sealed(state_frame(1.0), kT0 + 30)), Verdict::kAuthentic);
}

TEST(Authentication, EachDirectionSignsWithItsOwnKey) {
  FrameSealer node(key_of(1), Direction::kNodeToVehicle);
  CanFrame f = state_frame(1.0);  // a vehicle's message
  EXPECT_EQ(node.seal(f, kT0), Status::kInvalidArgument);
  CanFrame sp;
  ASSERT_EQ(encode(SetpointMsg{}, sp), Status::kOk);
  ASSERT_EQ(node.seal(sp, kT0), Status::kOk);
  FrameVerifier vehicle(key_of(1), Direction::kNodeToVehicle, kT0, kSkew);
  FrameVerifier node_side(key_of(1), Direction::kVehicleToNode, kT0, kSkew);
  EXPECT_EQ(vehicle.verify(received(sp, kT0)), Verdict::kAuthentic);
  EXPECT_EQ(node_side.verify(received(sp, kT0)), Verdict::kNotChecked);  // not an input of the node's
  // The same bytes under a vehicle identifier of the same layout do not verify.
  CanFrame moved = sp;
  moved.id = kVehicleStateId;
  moved.data[24] = 0;  // plans_taken is reserved in VEHICLE_STATE
  write_check(*find_message(kVehicleStateId), moved);
  EXPECT_EQ(node_side.verify(received(moved, kT0)), Verdict::kForged);
  CanFrame status;
  ASSERT_EQ(encode(PlannerStatus{}, status), Status::kOk);
  EXPECT_EQ(node.seal(status, kT0), Status::kInvalidArgument);
  EXPECT_EQ(vehicle.verify(status), Verdict::kNotChecked);
}

TEST(Authentication, AReplayedFrameIsRefusedAndTheWindowOnlyMovesForward) {
  Bus bus;
  const CanFrame a = bus.sealed(state_frame(1.0), kT0 + 1000);
  const CanFrame b = bus.sealed(state_frame(2.0), kT0 + 1000);  // same tick: the stamp still increases
  EXPECT_EQ(bus.node.verify(a), Verdict::kAuthentic);
  EXPECT_EQ(bus.node.verify(b), Verdict::kAuthentic);
  EXPECT_EQ(bus.node.verify(received(a, kT0 + 50'000)), Verdict::kReplayed);
  EXPECT_EQ(bus.node.verify(received(b, kT0 + 50'000)), Verdict::kReplayed);
  // Streams are per message: a command's window is its own.
  CanFrame c;
  ASSERT_EQ(encode(MissionCommand{}, c), Status::kOk);
  EXPECT_EQ(bus.node.verify(bus.sealed(c, kT0 + 500)), Verdict::kAuthentic);
}

TEST(Authentication, TheWindowsEdgesAreExact) {
  // The first frame may be as old as the receiver's start less the skew, and
  // as far ahead of its clock as the skew; one tick (10 us) more is refused.
  Bus bus;
  FrameSealer early(key_of(1), Direction::kVehicleToNode);
  CanFrame at_edge = state_frame(1.0), past_edge = state_frame(1.0);
  ASSERT_EQ(early.seal(past_edge, kT0 - kSkew - 10), Status::kOk);
  FrameSealer early2(key_of(1), Direction::kVehicleToNode);
  ASSERT_EQ(early2.seal(at_edge, kT0 - kSkew), Status::kOk);
  EXPECT_EQ(bus.node.verify(received(past_edge, kT0 + 5)), Verdict::kBeforeStart);
  EXPECT_EQ(bus.node.verify(received(at_edge, kT0 + 5)), Verdict::kAuthentic);

  FrameVerifier node(key_of(1), Direction::kVehicleToNode, kT0, kSkew);
  FrameSealer ahead(key_of(1), Direction::kVehicleToNode), too_far(key_of(1), Direction::kVehicleToNode);
  CanFrame ok = state_frame(1.0), far = state_frame(1.0);
  ASSERT_EQ(too_far.seal(far, kT0 + 1000 + kSkew + 10), Status::kOk);
  ASSERT_EQ(ahead.seal(ok, kT0 + 1000 + kSkew), Status::kOk);
  EXPECT_EQ(node.verify(received(far, kT0 + 1000)), Verdict::kFromTheFuture);
  EXPECT_EQ(node.verify(received(ok, kT0 + 1000)), Verdict::kAuthentic);
}

TEST(Authentication, FreshnessSurvivesARestartOfEitherEnd) {
  Bus bus;
  const CanFrame land = bus.sealed(state_frame(1.0), kT0 + 2'000'000);
  EXPECT_EQ(bus.node.verify(land), Verdict::kAuthentic);
  // The node restarts 1.5 s later: a frame it took before is older than its
  // new start, and refused although the new node never saw it.
  FrameVerifier restarted(key_of(1), Direction::kVehicleToNode, kT0 + 3'500'000, kSkew);
  EXPECT_EQ(restarted.verify(received(land, kT0 + 3'600'000)), Verdict::kBeforeStart);
  // The vehicle restarts: its stamps are its UTC, so they go on increasing.
  FrameSealer vehicle_again(key_of(1), Direction::kVehicleToNode);
  CanFrame f = state_frame(1.0);
  ASSERT_EQ(vehicle_again.seal(f, kT0 + 3'700'000), Status::kOk);
  EXPECT_EQ(restarted.verify(received(f, kT0 + 3'700'000)), Verdict::kAuthentic);
  EXPECT_EQ(bus.node.verify(received(f, kT0 + 3'700'000)), Verdict::kAuthentic);
  // A vehicle clock that jumped back: refused until it passes what was taken.
  FrameSealer jumped(key_of(1), Direction::kVehicleToNode);
  CanFrame back = state_frame(1.0);
  ASSERT_EQ(jumped.seal(back, kT0 + 3'000'000), Status::kOk);
  EXPECT_EQ(bus.node.verify(received(back, kT0 + 3'700'100)), Verdict::kReplayed);
}

TEST(Authentication, FreshnessTicksAreTenMicrosecondsSince2015) {
  EXPECT_EQ(freshness_ticks(1'420'070'400LL * 1'000'000), 0u);
  EXPECT_EQ(freshness_ticks(1'420'070'401LL * 1'000'000), 100'000u);
  EXPECT_EQ(freshness_ticks(0), 0u);  // a clock before 2015 is refused by the window, never wraps
  EXPECT_LE(freshness_ticks(4'102'444'800LL * 1'000'000), crypto::kFreshnessMax);  // 2100 fits 48 bits
}

std::unique_ptr<Scan> wall_scan() {
  auto s = std::make_unique<Scan>();
  s->beams = 100;
  s->angle_min = -3.0;
  s->angle_increment = 0.06;
  s->range_max = 10;
  for (int i = 0; i < s->beams; ++i) s->ranges[i] = 2.0f;
  return s;
}

struct SealedScan {
  CanFrame frames[kMaxScanFrames];
  std::size_t count = 0;
};

std::unique_ptr<SealedScan> sealed_scan(FrameSealer& sealer, std::uint16_t seq, std::int64_t at_us) {
  auto out = std::make_unique<SealedScan>();
  EXPECT_EQ(scan_to_frames(*wall_scan(), seq, out->frames, kMaxScanFrames, out->count), Status::kOk);
  for (std::size_t i = 0; i < out->count; ++i) {
    EXPECT_EQ(sealer.seal(out->frames[i], at_us), Status::kOk);
    out->frames[i].timestamp_us = at_us;
  }
  return out;
}

TEST(Authentication, ASegmentIsAuthenticOnlyInTheScanItWasSentIn) {
  Bus bus;
  const auto one = sealed_scan(bus.vehicle, 5, kT0 + 1000);
  const auto two = sealed_scan(bus.vehicle, 5, kT0 + 2000);  // the same seq (after a wrap), another scan
  ASSERT_EQ(one->count, 6u);
  EXPECT_EQ(bus.node.verify(one->frames[2]), Verdict::kNoScanMeta);  // before its META
  for (std::size_t i = 0; i < one->count; ++i) EXPECT_EQ(bus.node.verify(one->frames[i]), Verdict::kAuthentic) << i;
  EXPECT_EQ(bus.node.verify(two->frames[0]), Verdict::kAuthentic);
  EXPECT_EQ(bus.node.verify(one->frames[3]), Verdict::kForged);  // bound to the first scan's META
  EXPECT_EQ(bus.node.verify(two->frames[3]), Verdict::kAuthentic);
  EXPECT_EQ(bus.node.verify(received(one->frames[0], kT0 + 3000)), Verdict::kReplayed);
  // A forged META: its segments cannot be checked, and the last authentic scan stays the one.
  FrameSealer rogue(key_of(9), Direction::kVehicleToNode);
  const auto forged = sealed_scan(rogue, 6, kT0 + 4000);
  EXPECT_EQ(bus.node.verify(forged->frames[0]), Verdict::kForged);
  EXPECT_EQ(bus.node.verify(forged->frames[1]), Verdict::kNoScanMeta);
  EXPECT_EQ(bus.node.verify(two->frames[4]), Verdict::kAuthentic);
}

}  // namespace
}  // namespace dqp::protocol
