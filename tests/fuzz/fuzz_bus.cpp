// libFuzzer target: the node's bus side, as a hostile bus drives it. The
// input is a stream of frames (2 bytes id, 1 byte length, the data; see
// make_corpus.py), fed to the codec (every message definition and the typed
// decoders), the scan reassembly and the CAN vehicle link in front of the
// node loop, once as is and once behind authentication (bit 15 of a frame's
// id field: the rig seals it with the bus key first, as the vehicle would;
// bit 14: the last sealed frame is sent again, a replay). Any crash,
// sanitizer report or broken invariant is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include <dqp/hal/can_vehicle_link.hpp>
#include <dqp/test/loopback_can.hpp>
#include <dqp/protocol/authentication.hpp>
#include <dqp/protocol/messages.hpp>
#include <dqp/protocol/scan_transfer.hpp>

namespace {

using namespace dqp;
using namespace dqp::protocol;

void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_bus: invariant broken: %s\n", what);
  std::abort();
}

// A frame that decodes packs back to the same bytes (the codec is exact on
// whatever it accepts), and what it decodes to is inside the signals' ranges.
void check_codec(const CanFrame& f) {
  const MessageDef* d = find_message(f.id);
  if (d == nullptr) return;
  double values[kMaxValues];
  if (unpack(*d, f, values) != Status::kOk) return;
  CanFrame again;
  require(pack(*d, values, again) == Status::kOk, "a decoded frame does not encode");
  require(again.len == f.len && std::memcmp(again.data, f.data, f.len) == 0, "decode then encode changed the frame");
  VehicleState s;
  SetpointMsg sp;
  MissionCommand c;
  PlannerStatus st;
  Heartbeat hb;
  ScanMeta m;
  ScanData sd;
  switch (f.id) {
    case kVehicleStateId: (void)decode(f, s); break;
    case kSetpointId: (void)decode(f, sp); break;
    case kMissionCommandId:
      if (decode(f, c) == Status::kOk) require(c.action != CommandAction::kGoto || c.index < c.count, "a waypoint past its list");
      break;
    case kPlannerStatusId: (void)decode(f, st); break;
    case kHeartbeatId: (void)decode(f, hb); break;
    case kScanMetaId: (void)decode(f, m); break;
    case kScanDataId:
      if (decode(f, sd) == Status::kOk) require(sd.index < sd.count, "a segment past its scan");
      break;
    default: break;
  }
}

// Per input: a fresh link and assembler (small); the loopback bus is drained
// after every frame, so one serves every input.
constexpr std::int64_t kStartUs = 1'766'000'000LL * 1'000'000;

BusKey fuzz_key() {
  BusKey k;
  for (std::size_t i = 0; i < kBusKeyBytes; ++i) k.bytes[i] = static_cast<std::uint8_t>(i);
  return k;
}

struct Rig {
  Rig(hal::CanPort& port, hal::CanPort& keyed_port)
      : link(port), keyed(keyed_port), sealer(fuzz_key(), Direction::kVehicleToNode),
        verifier(fuzz_key(), Direction::kVehicleToNode, kStartUs, 100'000),
        node_sealer(fuzz_key(), Direction::kNodeToVehicle) {
    keyed.set_authentication(node_sealer, verifier);
  }
  hal::CanVehicleLink link, keyed;
  FrameSealer sealer;
  FrameVerifier verifier;
  FrameSealer node_sealer;
  ScanAssembler scans;
  Scan scan;
  CanFrame last_sealed;
  bool have_sealed = false;
};

// Feeds one frame to a link at receive time t_us; returns the inputs it made.
int feed(test::LoopbackCanPair::End& sender, hal::CanVehicleLink& link, const CanFrame& f, std::int64_t t_us, Scan& scan) {
  sender.set_time_us(t_us);
  (void)sender.send(f);
  link.pump(0);
  NodeInput in;
  int inputs = 0;
  while (link.poll(static_cast<double>(t_us - kStartUs) * 1e-6, in, scan)) {
    require(in.time_s <= static_cast<double>(t_us - kStartUs) * 1e-6 + 1e-9, "an input from the future");
    if (in.kind == NodeInput::Kind::kScan) require(scan.beams >= 1 && scan.beams <= Scan::kMaxBeams, "a bad scan from the link");
    ++inputs;
  }
  return inputs;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auto bus = std::make_unique<test::LoopbackCanPair>();
  static auto keyed_bus = std::make_unique<test::LoopbackCanPair>();
  const auto rig = std::make_unique<Rig>(bus->a, keyed_bus->a);
  rig->link.set_time_origin_us(kStartUs);
  rig->keyed.set_time_origin_us(kStartUs);
  std::int64_t t_us = kStartUs;
  std::size_t at = 0;
  std::uint32_t handed_over = 0;
  while (at + 3 <= size) {
    CanFrame f;
    const bool seal = data[at + 1] & 0x80, replay = data[at + 1] & 0x40;
    f.id = static_cast<std::uint32_t>(data[at] | (data[at + 1] << 8)) & 0x7FF;
    f.len = static_cast<std::uint8_t>(data[at + 2] & 0x7F);
    f.flags = CanFrame::kFd | CanFrame::kBitRateSwitch;
    if (data[at + 2] & 0x80) f.flags = 0;  // a classic frame
    at += 3;
    if (f.len > CanFrame::kMaxData) f.len = CanFrame::kMaxData;
    const std::size_t n = f.len <= size - at ? f.len : size - at;
    std::memcpy(f.data, data + at, n);
    at += n;
    check_codec(f);
    const ScanAssembler::Result r = rig->scans.accept(f);
    if (r == ScanAssembler::Result::kComplete) ++handed_over;
    require(rig->scans.completed() == handed_over, "a scan counted as taken but never handed over");
    if (r == ScanAssembler::Result::kComplete) {
      const Scan& s = rig->scans.scan();
      require(s.beams >= 1 && s.beams <= Scan::kMaxBeams, "a scan with no beams or too many");
      for (int i = 0; i < s.beams; ++i) require(s.ranges[i] >= 0.0f && s.ranges[i] <= 131.07f, "a range off the wire's scale");
    }
    require(rig->scans.partial() <= rig->scans.completed(), "more partial scans than scans");
    // The same frame through the node's link, at 1 ms steps of receive time.
    t_us += 1000;
    (void)feed(bus->b, rig->link, f, t_us, rig->scan);
    // And behind authentication: unsealed, it can only be refused or ignored.
    const LinkCounters before = rig->keyed.counters();
    // A replay needs a frame sealed before this one: without one, a frame
    // marked for both is sealed here, the original, and may be taken.
    const bool replayed = replay && rig->have_sealed;
    if (replayed) {
      f = rig->last_sealed;
    } else if (seal && rig->sealer.seal(f, t_us) == Status::kOk) {
      rig->last_sealed = f;
      rig->have_sealed = true;
    }
    const int made = feed(keyed_bus->b, rig->keyed, f, t_us, rig->scan);
    const LinkCounters after = rig->keyed.counters();
    require(after.unauthentic_frames + after.stale_frames <= before.unauthentic_frames + before.stale_frames + 1,
            "one frame refused twice");
    if (replayed && f.id != kScanDataId) require(made == 0, "a replayed frame was taken");
    if (!seal && !replay) require(made == 0 || find_message(f.id) == nullptr || !find_message(f.id)->authenticated(),
                                  "an unsealed frame was taken");
  }
  return 0;
}
