#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include <dqp/protocol/crc32.hpp>
#include <dqp/protocol/messages.hpp>
#include <dqp/protocol/ned.hpp>
#include <dqp/protocol/scan_transfer.hpp>

namespace dqp::protocol {

namespace {

// Writes a frame's end-to-end check again after a test changed its bytes, so
// what is tested is the check on the changed value, not the CRC.
void reseal(CanFrame& f) {
  const MessageDef* d = find_message(f.id);
  ASSERT_NE(d, nullptr);
  for (std::size_t i = 0; i < d->signal_count; ++i) {
    const SignalDef& s = d->signals[i];
    if (s.role != SignalRole::kChecksum) continue;
    const std::uint8_t id[4] = {static_cast<std::uint8_t>(f.id), static_cast<std::uint8_t>(f.id >> 8), 0, 0};
    const std::uint32_t crc = crc32c_final(crc32c_update(crc32c_update(crc32c_init(), id, 4), f.data, s.start_byte));
    for (int b = 0; b < 4; ++b) f.data[s.start_byte + b] = static_cast<std::uint8_t>(crc >> (8 * b));
  }
}

// Every message at the bottom, the top and the middle of each signal's range
// survives pack -> unpack to within half a step of its scale.
TEST(Codec, EveryMessageRoundTripsAtItsRangeLimits) {
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    const MessageDef& d = kMessages[m];
    ASSERT_LE(d.value_count(), kMaxValues) << d.name;
    ASSERT_TRUE(valid_fd_length(d.length)) << d.name;
    for (int end = 0; end < 3; ++end) {
      double in[kMaxValues], out[kMaxValues];
      std::size_t v = 0;
      for (std::size_t i = 0; i < d.signal_count; ++i)
        for (int k = 0; k < d.signals[i].repeat; ++k) {
          const SignalDef& s = d.signals[i];
          in[v++] = end == 0 ? s.min : end == 1 ? s.max : 0.5 * (s.min + s.max);
        }
      CanFrame f;
      ASSERT_EQ(pack(d, in, f), Status::kOk) << d.name << " end " << end;
      EXPECT_EQ(f.id, d.id);
      EXPECT_EQ(f.len, d.length);
      ASSERT_EQ(unpack(d, f, out), Status::kOk) << d.name;
      v = 0;
      for (std::size_t i = 0; i < d.signal_count; ++i)
        for (int k = 0; k < d.signals[i].repeat; ++k, ++v)
          if (d.signals[i].role != SignalRole::kChecksum)  // written by pack, whatever it was given
            EXPECT_NEAR(out[v], in[v], d.signals[i].scale / 2 + 1e-9) << d.name << "." << d.signals[i].name;
    }
  }
}

TEST(Codec, SignalsDoNotOverlapAndFitTheirFrame) {
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    const MessageDef& d = kMessages[m];
    std::vector<int> owner(d.length, -1);
    for (std::size_t i = 0; i < d.signal_count; ++i) {
      const SignalDef& s = d.signals[i];
      for (int b = 0; b < s.bytes * s.repeat; ++b) {
        ASSERT_LT(s.start_byte + b, d.length) << d.name << "." << s.name;
        EXPECT_EQ(owner[s.start_byte + b], -1) << d.name << "." << s.name << " overlaps";
        owner[s.start_byte + b] = static_cast<int>(i);
      }
    }
    EXPECT_EQ(find_message(d.id), &d);
  }
  EXPECT_EQ(find_message(0x7FF), nullptr);
}

TEST(Codec, TypedMessagesRoundTrip) {
  VehicleState s{123.456, Vec3(-12.345, 67.891, 3.2), Vec3(1.5, -2.25, 0.125), -3.1};
  CanFrame f;
  ASSERT_EQ(encode(s, f), Status::kOk);
  VehicleState back;
  ASSERT_EQ(decode(f, back), Status::kOk);
  EXPECT_NEAR(back.time_s, s.time_s, 5e-4);
  EXPECT_NEAR((back.position - s.position).norm(), 0.0, 1e-3);
  EXPECT_NEAR((back.velocity - s.velocity).norm(), 0.0, 1e-3);
  EXPECT_NEAR(back.yaw, s.yaw, 1e-4);

  MissionCommand c{9, CommandAction::kGoto, 2, 5, Vec3(25.0, -4.5, 0.0)};
  ASSERT_EQ(encode(c, f), Status::kOk);
  MissionCommand cb;
  ASSERT_EQ(decode(f, cb), Status::kOk);
  EXPECT_EQ(cb.seq, 9);
  EXPECT_EQ(cb.action, CommandAction::kGoto);
  EXPECT_EQ(cb.index, 2);
  EXPECT_EQ(cb.count, 5);
  EXPECT_NEAR((cb.point - c.point).norm(), 0.0, 1e-9);

  PlannerStatus st;
  st.mode = NodeMode::kFailsafe;
  st.faults = kFaultStateTimeout | kFaultDeadline;
  st.plans = 65535;
  st.last_plan_ms = 6553.5;
  st.last_episodes = 3000;
  st.deadline_overruns = 7;
  st.rejected_frames = 4294967295u;
  st.dropped_scans = 12;
  st.scans = 999;
  ASSERT_EQ(encode(st, f), Status::kOk);
  PlannerStatus sb;
  ASSERT_EQ(decode(f, sb), Status::kOk);
  EXPECT_EQ(sb.mode, NodeMode::kFailsafe);
  EXPECT_EQ(sb.faults, st.faults);
  EXPECT_EQ(sb.plans, 65535);
  EXPECT_NEAR(sb.last_plan_ms, 6553.5, 0.05);
  EXPECT_EQ(sb.last_episodes, 3000);
  EXPECT_EQ(sb.rejected_frames, 4294967295u);
  EXPECT_EQ(sb.scans, 999);

  Heartbeat hb{4294967.0, 65535, NodeMode::kReached};
  ASSERT_EQ(encode(hb, f), Status::kOk);
  Heartbeat hbb;
  ASSERT_EQ(decode(f, hbb), Status::kOk);
  EXPECT_EQ(hbb.counter, 65535);
  EXPECT_EQ(hbb.mode, NodeMode::kReached);
}

TEST(Codec, ValuesOutsideTheirRangeAreRefusedNotClamped) {
  CanFrame f;
  SetpointMsg sp;
  sp.velocity.x() = 40.0;  // beyond +-32.767 m/s
  EXPECT_EQ(encode(sp, f), Status::kInvalidArgument);
  sp.velocity.x() = NAN;
  EXPECT_EQ(encode(sp, f), Status::kInvalidArgument);
  sp.velocity.x() = 0.0;
  sp.yaw = 3.2;  // beyond pi
  EXPECT_EQ(encode(sp, f), Status::kInvalidArgument);
  sp.yaw = 0.0;
  sp.position.y() = 3e6;  // beyond 2,147 km
  EXPECT_EQ(encode(sp, f), Status::kInvalidArgument);
  sp.position.y() = -2147483.648;
  EXPECT_EQ(encode(sp, f), Status::kOk);
  // Below the range as above it.
  sp.velocity.x() = -40.0;
  EXPECT_EQ(encode(sp, f), Status::kInvalidArgument);
  sp.velocity.x() = 0.0;
  sp.yaw = -3.2;
  EXPECT_EQ(encode(sp, f), Status::kInvalidArgument);
  sp.yaw = 0.0;
  sp.position.y() = -3e6;
  EXPECT_EQ(encode(sp, f), Status::kInvalidArgument);
}

TEST(Codec, MalformedFramesAreRejected) {
  VehicleState s;
  CanFrame f;
  ASSERT_EQ(encode(s, f), Status::kOk);
  VehicleState out;
  CanFrame shorter = f;
  shorter.len = 20;
  EXPECT_EQ(decode(shorter, out), Status::kInvalidArgument);
  CanFrame other = f;
  other.id = kSetpointId;
  EXPECT_EQ(decode(other, out), Status::kInvalidArgument);
  CanFrame error = f;
  error.flags |= CanFrame::kError;
  EXPECT_EQ(decode(error, out), Status::kInvalidArgument);
  // A yaw whose raw value lies beyond pi.
  CanFrame yaw = f;
  yaw.data[22] = 0xFF;
  yaw.data[23] = 0x7F;  // 32767 * 1e-4 = 3.2767 rad
  reseal(yaw);
  EXPECT_EQ(decode(yaw, out), Status::kInvalidArgument);
  // An action no command has, and a waypoint index past its count.
  MissionCommand c;
  ASSERT_EQ(encode(c, f), Status::kOk);
  MissionCommand cb;
  CanFrame action = f;
  action.data[1] = 9;
  reseal(action);
  EXPECT_EQ(decode(action, cb), Status::kInvalidArgument);
  CanFrame index = f;
  index.data[2] = 1;
  index.data[3] = 1;
  reseal(index);
  EXPECT_EQ(decode(index, cb), Status::kInvalidArgument);
  // A reserved byte that is not zero, even under a valid check (found by
  // the bus fuzzer: such a frame decoded, then encoded to other bytes).
  SetpointMsg sp;
  CanFrame reserved;
  ASSERT_EQ(encode(sp, reserved), Status::kOk);
  reserved.data[26] = 1;  // SETPOINT bytes 25-27 are reserved
  reseal(reserved);
  EXPECT_EQ(decode(reserved, sp), Status::kInvalidArgument);
  // Resealed, the unchanged frame decodes: the rejections above were the values'.
  CanFrame same = f;
  reseal(same);
  EXPECT_EQ(decode(same, cb), Status::kOk);
}

// Every message carries an end-to-end CRC: any one flipped bit of the
// payload, or the same payload under another identifier, is refused.
TEST(Codec, EveryBitFlipOfAControlMessageIsCaught) {
  int protected_messages = 0;
  for (std::size_t m = 0; m < kMessageCount; ++m) {
    const MessageDef& d = kMessages[m];
    const bool has_check = d.signal_of(SignalRole::kChecksum) != nullptr;
    if (!has_check) continue;
    ++protected_messages;
    double zero[kMaxValues] = {};
    for (std::size_t i = 0, v = 0; i < d.signal_count; ++i)
      for (int k = 0; k < d.signals[i].repeat; ++k, ++v) zero[v] = std::max(0.0, d.signals[i].min);
    CanFrame f;
    ASSERT_EQ(pack(d, zero, f), Status::kOk) << d.name;
    double out[kMaxValues];
    ASSERT_EQ(unpack(d, f, out), Status::kOk) << d.name;
    for (int bit = 0; bit < 8 * d.length; ++bit) {
      CanFrame flipped = f;
      flipped.data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
      EXPECT_EQ(unpack(d, flipped, out), Status::kInvalidArgument) << d.name << " bit " << bit;
    }
  }
  EXPECT_EQ(protected_messages, static_cast<int>(kMessageCount));  // every message
  VehicleState s;
  CanFrame f;
  ASSERT_EQ(encode(s, f), Status::kOk);
  f.id = kSetpointId;  // same length, same layout: only the check tells them apart
  SetpointMsg sp;
  EXPECT_EQ(decode(f, sp), Status::kInvalidArgument);
}

TEST(Crc32c, MatchesTheStandardCheckValue) {
  const std::uint8_t text[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc32c(text, sizeof text), 0xE3069283u);
  static_assert(crc32c(nullptr, 0) == 0u);
}

std::unique_ptr<Scan> sample_scan(int beams) {
  auto s = std::make_unique<Scan>();
  s->beams = beams;
  s->stamp_s = 12.34;
  s->origin = Vec3(3.5, -1.25, 3.2);
  s->yaw = 0.75;
  s->angle_min = -M_PI;
  s->angle_increment = 2 * M_PI / beams;
  s->range_max = 10.0;
  for (int i = 0; i < beams; ++i) s->ranges[i] = static_cast<float>(0.3 + 0.017 * i);
  s->ranges[3] = 0.0f;                // no return
  s->ranges[4] = std::nanf("");       // no return either
  s->ranges[5] = 25.0f;               // beyond the range: nothing seen
  return s;
}

struct ScanFrames {
  CanFrame frames[kMaxScanFrames];
  std::size_t count = 0;
};

std::unique_ptr<ScanFrames> frames_of(const Scan& s, std::uint16_t seq) {
  auto f = std::make_unique<ScanFrames>();
  EXPECT_EQ(scan_to_frames(s, seq, f->frames, kMaxScanFrames, f->count), Status::kOk);
  return f;
}

TEST(ScanTransfer, AScanRoundTripsInTwoMillimetreSteps) {
  const auto s = sample_scan(360);
  const auto f = frames_of(*s, 41);
  ASSERT_EQ(f->count, 1u + 15u);  // META + ceil(360 / 24)
  auto rx = std::make_unique<ScanAssembler>();
  for (std::size_t i = 0; i + 1 < f->count; ++i) EXPECT_EQ(rx->accept(f->frames[i]), ScanAssembler::Result::kPending);
  ASSERT_EQ(rx->accept(f->frames[f->count - 1]), ScanAssembler::Result::kComplete);
  const Scan& r = rx->scan();
  EXPECT_EQ(r.beams, 360);
  EXPECT_NEAR(r.stamp_s, 12.34, 1e-3);
  EXPECT_NEAR((r.origin - s->origin).norm(), 0.0, 1e-3);
  EXPECT_NEAR(r.yaw, 0.75, 1e-4);
  EXPECT_NEAR(r.angle_increment * 359, s->angle_increment * 359, 1e-6);  // the last beam lands where it should
  EXPECT_NEAR(r.range_max, 10.0, 1e-9);
  for (int i = 0; i < 360; ++i) {
    if (i == 3 || i == 4) {
      EXPECT_EQ(r.ranges[i], 0.0f) << i;
    } else if (i == 5) {
      EXPECT_NEAR(r.ranges[i], 10.0f, 1e-6);
    } else {
      EXPECT_NEAR(r.ranges[i], s->ranges[i], 0.0011) << i;
    }
  }
  EXPECT_EQ(rx->completed(), 1u);
  EXPECT_EQ(rx->dropped(), 0u);
}

TEST(ScanTransfer, SegmentsInAnyOrderBeforeTheLastMakeTheScan) {
  const auto s = sample_scan(200);
  const auto f = frames_of(*s, 7);
  auto rx = std::make_unique<ScanAssembler>();
  EXPECT_EQ(rx->accept(f->frames[0]), ScanAssembler::Result::kPending);
  for (std::size_t i = f->count - 2; i >= 1; --i) EXPECT_EQ(rx->accept(f->frames[i]), ScanAssembler::Result::kPending);
  EXPECT_EQ(rx->accept(f->frames[f->count - 1]), ScanAssembler::Result::kComplete);
  EXPECT_NEAR(rx->scan().ranges[199], s->ranges[199], 0.0011);
  EXPECT_NEAR(rx->scan().ranges[0], s->ranges[0], 0.0011);
  EXPECT_EQ(rx->partial(), 0u);
}

TEST(ScanTransfer, ALostSegmentCostsItsBeamsNotTheScan) {
  const auto a = sample_scan(120);  // 5 segments of kBeamsPerSegment
  const auto fa = frames_of(*a, 1);
  const int b = kBeamsPerSegment;
  auto rx = std::make_unique<ScanAssembler>();
  for (std::size_t i = 0; i + 1 < fa->count; ++i)
    if (i != 2) EXPECT_EQ(rx->accept(fa->frames[i]), ScanAssembler::Result::kPending);
  ASSERT_EQ(rx->accept(fa->frames[fa->count - 1]), ScanAssembler::Result::kComplete);
  // Frame 2 is segment 1: its beams read "no return"; the rest are there.
  for (int i = 0; i < 120; ++i)
    if (i >= b && i < 2 * b) EXPECT_EQ(rx->scan().ranges[i], 0.0f) << i;
    else if (i > 5) EXPECT_NEAR(rx->scan().ranges[i], a->ranges[i], 0.0011) << i;
  EXPECT_EQ(rx->partial(), 1u);
  EXPECT_EQ(rx->missing_segments(), 1u);
  EXPECT_EQ(rx->dropped(), 0u);
}

TEST(ScanTransfer, ALostLastSegmentHandsTheScanOverWithTheNextMeta) {
  const auto a = sample_scan(120);
  const auto fa = frames_of(*a, 1), fb = frames_of(*a, 2);
  auto rx = std::make_unique<ScanAssembler>();
  for (std::size_t i = 0; i + 1 < fa->count; ++i) EXPECT_EQ(rx->accept(fa->frames[i]), ScanAssembler::Result::kPending);
  EXPECT_EQ(rx->accept(fb->frames[0]), ScanAssembler::Result::kComplete);  // scan 1, without its last segment
  EXPECT_EQ(rx->scan().ranges[119], 0.0f);
  for (std::size_t i = 1; i + 1 < fb->count; ++i) rx->accept(fb->frames[i]);
  EXPECT_EQ(rx->accept(fb->frames[fb->count - 1]), ScanAssembler::Result::kComplete);
  EXPECT_EQ(rx->completed(), 2u);
  EXPECT_EQ(rx->partial(), 1u);
}

// Scan 1 loses its last segment and scan 2 its META: scan 1 is still handed
// over, by scan 2's first segment, and scan 2 counts as one lost scan.
TEST(ScanTransfer, APartialScanIsHandedOverWhenTheNextScansMetaIsLostToo) {
  const auto a = sample_scan(120);
  const auto fa = frames_of(*a, 1), fb = frames_of(*a, 2);
  auto rx = std::make_unique<ScanAssembler>();
  for (std::size_t i = 0; i + 1 < fa->count; ++i) EXPECT_EQ(rx->accept(fa->frames[i]), ScanAssembler::Result::kPending);
  ASSERT_EQ(rx->accept(fb->frames[1]), ScanAssembler::Result::kComplete);
  EXPECT_NEAR(rx->scan().ranges[10], a->ranges[10], 0.0011);
  EXPECT_EQ(rx->scan().ranges[119], 0.0f);
  for (std::size_t i = 2; i < fb->count; ++i) EXPECT_EQ(rx->accept(fb->frames[i]), ScanAssembler::Result::kRejected);
  EXPECT_EQ(rx->completed(), 1u);
  EXPECT_EQ(rx->partial(), 1u);
  EXPECT_EQ(rx->dropped(), 1u);
}

TEST(ScanTransfer, ARepeatedSegmentIsRejectedAndTheScanStillArrives) {
  const auto s = sample_scan(90);
  const auto f = frames_of(*s, 3);
  auto rx = std::make_unique<ScanAssembler>();
  rx->accept(f->frames[0]);
  rx->accept(f->frames[1]);
  EXPECT_EQ(rx->accept(f->frames[1]), ScanAssembler::Result::kRejected);
  for (std::size_t i = 2; i + 1 < f->count; ++i) EXPECT_EQ(rx->accept(f->frames[i]), ScanAssembler::Result::kPending);
  EXPECT_EQ(rx->accept(f->frames[f->count - 1]), ScanAssembler::Result::kComplete);
  EXPECT_EQ(rx->partial(), 0u);
  EXPECT_EQ(rx->rejected(), 1u);
}

TEST(ScanTransfer, ACorruptRangeFailsItsSegmentsCheck) {
  const auto s = sample_scan(90);
  auto f = frames_of(*s, 4);
  f->frames[2].data[10] ^= 0x04;  // one bit of one range of segment 1
  auto rx = std::make_unique<ScanAssembler>();
  rx->accept(f->frames[0]);
  rx->accept(f->frames[1]);
  EXPECT_EQ(rx->accept(f->frames[2]), ScanAssembler::Result::kRejected);
  for (std::size_t i = 3; i + 1 < f->count; ++i) rx->accept(f->frames[i]);
  EXPECT_EQ(rx->accept(f->frames[f->count - 1]), ScanAssembler::Result::kComplete);
  EXPECT_EQ(rx->scan().ranges[31], 0.0f);  // the corrupt segment's beams are left out
  EXPECT_EQ(rx->partial(), 1u);
}

TEST(ScanTransfer, SegmentsWithoutTheirMetaAreDroppedAsOneScan) {
  const auto s = sample_scan(90);
  const auto f = frames_of(*s, 5);
  auto rx = std::make_unique<ScanAssembler>();
  for (std::size_t i = 1; i < f->count; ++i) EXPECT_NE(rx->accept(f->frames[i]), ScanAssembler::Result::kComplete);
  EXPECT_EQ(rx->dropped(), 1u);  // one scan lost, not one per segment
  EXPECT_EQ(rx->rejected(), f->count - 1);
}

TEST(ScanTransfer, TheLargestScanRoundTripsAndOneBeamMoreIsRefused) {
  const auto s = sample_scan(Scan::kMaxBeams);
  s->ranges[Scan::kMaxBeams - 1] = 4.25f;
  const auto f = frames_of(*s, 7);
  auto rx = std::make_unique<ScanAssembler>();
  for (std::size_t i = 0; i + 1 < f->count; ++i) EXPECT_EQ(rx->accept(f->frames[i]), ScanAssembler::Result::kPending);
  ASSERT_EQ(rx->accept(f->frames[f->count - 1]), ScanAssembler::Result::kComplete);
  EXPECT_EQ(rx->scan().beams, Scan::kMaxBeams);
  EXPECT_NEAR(rx->scan().ranges[Scan::kMaxBeams - 1], 4.25, 1e-3);
  s->beams = Scan::kMaxBeams + 1;
  auto more = std::make_unique<ScanFrames>();
  EXPECT_EQ(scan_to_frames(*s, 8, more->frames, kMaxScanFrames, more->count), Status::kInvalidArgument);
}

TEST(ScanTransfer, TooFewFramesOrNoBeamsAreRefused) {
  const auto s = sample_scan(90);
  CanFrame frames[3];
  std::size_t n = 0;
  EXPECT_EQ(scan_to_frames(*s, 1, frames, 3, n), Status::kCapacityExceeded);
  auto empty = std::make_unique<Scan>();
  EXPECT_EQ(scan_to_frames(*empty, 1, frames, 3, n), Status::kInvalidArgument);
}

}  // namespace

// docs/can-protocol.md's worked example, "The flight controller's frame":
// the vehicle 10 m east and 5 m north of the origin, 3.2 m up, flying east
// at 2 m/s and climbing at 0.5 m/s, facing east; then facing north, and
// south-west.
TEST(Protocol, TheDocumentedEnuToNedExampleHolds) {
  const Vec3 position(10, 5, 3.2), velocity(2, 0, 0.5);
  EXPECT_EQ(protocol::enu_to_ned(position), Vec3(5, 10, -3.2));
  EXPECT_EQ(protocol::enu_to_ned(velocity), Vec3(0, 2, -0.5));
  EXPECT_EQ(protocol::ned_to_enu(protocol::enu_to_ned(position)), position);
  EXPECT_NEAR(protocol::enu_yaw_to_ned(0.0), M_PI / 2, 1e-12);        // east: 90 degrees clockwise from north
  EXPECT_NEAR(protocol::enu_yaw_to_ned(M_PI / 2), 0.0, 1e-12);        // north
  EXPECT_NEAR(protocol::enu_yaw_to_ned(-3 * M_PI / 4), -3 * M_PI / 4, 1e-12);  // south-west: 225 = -135 degrees
  EXPECT_NEAR(protocol::enu_yaw_to_ned(M_PI), -M_PI / 2, 1e-12);      // west
  EXPECT_NEAR(protocol::enu_yaw_to_ned(-M_PI / 2), M_PI, 1e-12);      // south: pi, not -pi
  for (double yaw = -M_PI + 0.05; yaw <= M_PI; yaw += 0.1)
    EXPECT_NEAR(protocol::ned_yaw_to_enu(protocol::enu_yaw_to_ned(yaw)), yaw, 1e-12) << yaw;
}

}  // namespace dqp::protocol
