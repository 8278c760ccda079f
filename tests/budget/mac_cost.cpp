// The authentication's cost per frame, for the budget mac.instructions_per_frame:
// seals and verifies N frames of every authenticated message in turn, as both
// ends of the bus do. budget.py counts the instructions of N frames and of
// none under qemu's instruction counter; the difference over N is the cost of
// one frame (seal at the sender plus verify at the receiver).
#include <cstdio>
#include <cstdlib>

#include <dqp/protocol/authentication.hpp>
#include <dqp/protocol/scan_transfer.hpp>

int main(int argc, char** argv) {
  using namespace dqp::protocol;
  const int n = argc == 2 ? std::atoi(argv[1]) : -1;
  if (n < 0) {
    std::printf("usage: dqp-mac-cost N\n  seals and verifies N frames (every authenticated message in turn)\n");
    return argc == 2 ? 2 : 0;
  }
  BusKey key;
  for (std::size_t i = 0; i < kBusKeyBytes; ++i) key.bytes[i] = static_cast<std::uint8_t>(i * 7);
  const std::int64_t t0 = 1'766'000'000LL * 1'000'000;
  FrameSealer vehicle(key, Direction::kVehicleToNode), node(key, Direction::kNodeToVehicle);
  FrameVerifier at_node(key, Direction::kVehicleToNode, t0, 100'000), at_vehicle(key, Direction::kNodeToVehicle, t0, 100'000);
  dqp::CanFrame templates[6];
  (void)encode(VehicleState{}, templates[0]);
  (void)encode(MissionCommand{}, templates[1]);
  ScanMeta meta;
  meta.segments = 1;
  meta.beams = 1;
  (void)encode(meta, templates[2]);
  ScanData data;
  data.count = 1;
  (void)encode(data, templates[3]);
  (void)encode(SetpointMsg{}, templates[4]);
  (void)encode(Heartbeat{}, templates[5]);
  int authentic = 0;
  for (int k = 0; k < n; ++k) {
    dqp::CanFrame f = templates[k % 6];
    const std::int64_t t = t0 + 1000LL * k;
    const bool from_node = k % 6 >= 4;
    if ((from_node ? node : vehicle).seal(f, t) != dqp::Status::kOk) return 1;
    f.timestamp_us = t;
    authentic += (from_node ? at_vehicle : at_node).verify(f) == Verdict::kAuthentic;
  }
  if (authentic != n) {
    std::fprintf(stderr, "dqp-mac-cost: %d of %d frames verified\n", authentic, n);
    return 1;
  }
  return 0;
}
