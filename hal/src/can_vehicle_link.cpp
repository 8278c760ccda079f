#include "dqp/hal/can_vehicle_link.hpp"

namespace dqp::hal {

using namespace dqp::protocol;

int CanVehicleLink::pump(std::int64_t timeout_ns) {
  int n = 0;
  CanFrame f;
  while (port_.receive(f, n == 0 ? timeout_ns : 0) == CanResult::kOk) {
    take(f);
    ++n;
  }
  return n;
}

void CanVehicleLink::take(const CanFrame& f) {
  switch (f.id) {
    case kVehicleStateId: {
      VehicleState s;
      if (decode(f, s) != Status::kOk) break;
      state_ = s;  // only the newest state matters
      state_ready_ = true;
      return;
    }
    case kMissionCommandId: {
      MissionCommand c;
      if (decode(f, c) != Status::kOk) break;
      if (command_count_ == kCommandQueue) break;  // a flood of commands: the excess is rejected
      commands_[(command_head_ + command_count_) % kCommandQueue] = c;
      ++command_count_;
      return;
    }
    case kScanMetaId:
    case kScanDataId:
      // The assembler counts what it rejects and drops.
      if (scans_.accept(f) == ScanAssembler::Result::kComplete) {
        scan_ = scans_.scan();
        scan_ready_ = true;
      }
      return;
    case kSetpointId:
    case kHeartbeatId:
    case kPlannerStatusId:
      ++foreign_;  // another node is talking on this bus
      return;
    default:
      break;
  }
  ++rejected_;
}

bool CanVehicleLink::poll_state(VehicleState& state) {
  if (!state_ready_) return false;
  state = state_;
  state_ready_ = false;
  return true;
}

bool CanVehicleLink::poll_command(MissionCommand& command) {
  if (command_count_ == 0) return false;
  command = commands_[command_head_];
  command_head_ = (command_head_ + 1) % kCommandQueue;
  --command_count_;
  return true;
}

bool CanVehicleLink::poll(double /*t: scans come when the bus brings them*/, Scan& scan) {
  if (!scan_ready_) return false;
  scan = scan_;
  scan_ready_ = false;
  return true;
}

void CanVehicleLink::send(const CanFrame& f, Status encoded) {
  if (encoded != Status::kOk || port_.send(f) != CanResult::kOk) ++send_failures_;
}

void CanVehicleLink::send_setpoint(const SetpointMsg& m) {
  CanFrame f;
  send(f, encode(m, f));
}
void CanVehicleLink::send_status(const PlannerStatus& m) {
  CanFrame f;
  send(f, encode(m, f));
}
void CanVehicleLink::send_heartbeat(const Heartbeat& m) {
  CanFrame f;
  send(f, encode(m, f));
}

LinkCounters CanVehicleLink::counters() const {
  LinkCounters c;
  c.rejected_frames = rejected_ + scans_.rejected();
  c.dropped_scans = scans_.dropped();
  c.bus_fault = port_.state() != BusState::kActive;
  return c;
}

}  // namespace dqp::hal
