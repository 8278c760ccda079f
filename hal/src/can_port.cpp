#include <dqp/hal/can_port.hpp>

namespace dqp::hal {

const char* to_string(CanResult r) {
  switch (r) {
    case CanResult::kOk: return "ok";
    case CanResult::kTimeout: return "timeout";
    case CanResult::kWouldBlock: return "transmit queue full";
    case CanResult::kBusOff: return "bus-off";
    case CanResult::kDown: return "interface down";
    case CanResult::kError: return "error";
  }
  return "unknown";
}

const char* to_string(BusState s) {
  switch (s) {
    case BusState::kActive: return "error-active";
    case BusState::kWarning: return "error-warning";
    case BusState::kPassive: return "error-passive";
    case BusState::kBusOff: return "bus-off";
  }
  return "unknown";
}

}  // namespace dqp::hal
