#include <dqp/hal/can_vehicle_link.hpp>

#include <dqp/protocol/dispatch.hpp>

namespace dqp::hal {

using namespace dqp::protocol;

int CanVehicleLink::pump(std::int64_t timeout_ns) {
  int n = 0;
  while (count_ < kQueue && port_.receive(queue_[(head_ + count_) % kQueue], n == 0 ? timeout_ns : 0) == CanResult::kOk) {
    ++count_;
    ++n;
  }
  return n;
}

bool CanVehicleLink::poll(double up_to, NodeInput& input, Scan& scan) {
  while (count_ > 0) {
    const CanFrame& f = queue_[head_];
    const double t = node_time(f);
    if (t > up_to) return false;
    const bool made = take(f, input, scan);
    head_ = (head_ + 1) % kQueue;
    --count_;
    if (made) {
      input.time_s = t;
      return true;
    }
  }
  return false;
}

namespace {

// What the node takes from the bus: the vehicle's state, mission commands and
// scans (through the assembler, which counts what it rejects and drops).
struct NodeInputs {
  NodeInput& input;
  Scan& scan;
  ScanAssembler& scans;
  bool made = false;

  void on(const VehicleState& m) {
    input.state = m;
    input.kind = NodeInput::Kind::kState;
    made = true;
  }
  void on(const MissionCommand& m) {
    input.command = m;
    input.kind = NodeInput::Kind::kCommand;
    made = true;
  }
  void on_scan_frame(const CanFrame& f) {
    if (scans.accept(f) != ScanAssembler::Result::kComplete) return;
    scan = scans.scan();
    input.kind = NodeInput::Kind::kScan;
    made = true;
  }
};

}  // namespace

bool CanVehicleLink::authentic(const CanFrame& f) {
  if (verifier_ == nullptr) return true;
  const Verdict v = verifier_->verify(f);
  if (v == Verdict::kForged) ++unauthentic_;
  if (stale(v)) ++stale_;
  // A damaged frame is refused here, not by the decoder: with a key nothing
  // unchecked may have an effect (a corrupt SCAN_META would end the scan in
  // progress).
  if (v == Verdict::kMalformed) ++rejected_;
  if (v == Verdict::kNoScanMeta) {
    // A segment whose META was lost or forged cannot be checked: rejected,
    // its scan counted lost once, and kept from the assembler (where a
    // segment of another scan would end the one in progress).
    ++rejected_;
    const std::uint16_t seq = static_cast<std::uint16_t>(f.data[0] | f.data[1] << 8);
    if (!have_orphan_ || seq != orphan_seq_) ++orphan_scans_;
    have_orphan_ = true;
    orphan_seq_ = seq;
  }
  return v == Verdict::kAuthentic || v == Verdict::kNotChecked;
}

bool CanVehicleLink::take(const CanFrame& f, NodeInput& input, Scan& scan) {
  if (!authentic(f)) return false;
  NodeInputs inputs{input, scan, scans_};
  switch (dispatch(f, inputs)) {
    case Dispatched::kTaken: return inputs.made;
    case Dispatched::kIgnored:  // a node's output
      ++foreign_;  // another node is talking on this bus
      return false;
    case Dispatched::kRejected:
    case Dispatched::kUnknown: break;
  }
  ++rejected_;
  return false;
}

void CanVehicleLink::send(CanFrame& f, Status encoded, double time_s) {
  // Sealed at the message's own node time, not the wall clock's: a replay of
  // the log seals every frame the same.
  if (encoded == Status::kOk && sealer_ != nullptr && find_message(f.id)->authenticated())
    encoded = sealer_->seal(f, origin_us_ + static_cast<std::int64_t>(time_s * 1e6 + 0.5));
  if (encoded != Status::kOk || port_.send(f) != CanResult::kOk) ++send_failures_;
}

void CanVehicleLink::send_setpoint(const SetpointMsg& m) {
  CanFrame f;
  send(f, encode(m, f), m.time_s);
}
void CanVehicleLink::send_status(const PlannerStatus& m) {
  CanFrame f;
  send(f, encode(m, f), 0.0);  // CRC-only: not sealed
}
void CanVehicleLink::send_heartbeat(const Heartbeat& m) {
  CanFrame f;
  send(f, encode(m, f), m.time_s);
}

LinkCounters CanVehicleLink::counters() const {
  LinkCounters c;
  c.rejected_frames = rejected_ + scans_.rejected();
  c.dropped_scans = scans_.dropped() + orphan_scans_;
  c.partial_scans = scans_.partial();
  c.lost_frames = static_cast<std::uint32_t>(port_.stats().rx_overflows);
  c.unauthentic_frames = unauthentic_;
  c.stale_frames = stale_;
  c.bus_fault = port_.state() != BusState::kActive;
  return c;
}

}  // namespace dqp::hal
