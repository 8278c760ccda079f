#include <dqp/sim/bus_vehicle.hpp>

#include <chrono>
#include <cstdio>
#include <thread>

#include <dqp/protocol/dispatch.hpp>

namespace dqp::sim {

BusVehicle::BusVehicle(hal::CanPort& port, const BusFaults& faults)
    : port_(port), faults_(faults), rng_(faults.seed * 7919 + 17) {}

void BusVehicle::flood(double t) {
  if (faults_.flood_at < 0 || t < faults_.flood_at || t >= faults_.flood_at + faults_.flood_for) {
    flood_until_ = t;
    return;
  }
  CanFrame f;
  f.id = 0x7FF;  // no message of the protocol: lowest priority
  f.flags = CanFrame::kFd | CanFrame::kBitRateSwitch;
  f.len = 64;
  const double each = protocol::frame_time_s(f, 1e6, 5e6);
  for (; flood_until_ + each <= t; flood_until_ += each) {
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng_());
    put(f);
    ++flooded;
  }
}

void BusVehicle::send_state(const protocol::VehicleState& s) {
  CanFrame f;
  if (protocol::encode(s, f) == Status::kOk) send(f);
}

void BusVehicle::send_scan(const Scan& scan) {
  std::size_t n = 0;
  if (protocol::scan_to_frames(scan, scan_seq_++, frames_, protocol::kMaxScanFrames, n) != Status::kOk) return;
  for (std::size_t i = 0; i < n; ++i) send(frames_[i]);
}

void BusVehicle::send_command(const protocol::MissionCommand& c) {
  CanFrame f;
  if (protocol::encode(c, f) == Status::kOk) send(f);
}

void BusVehicle::pump(double t) {
  pump_t_ = t;
  CanFrame f;
  while (port_.receive(f, 0) == hal::CanResult::kOk) {
    count(f);
    if (lose()) {  // lost on its way to the vehicle
      ++dropped_rx;
      continue;
    }
    (void)protocol::dispatch(f, *this);  // what does not decode is not acted on
  }
}

void BusVehicle::on(const protocol::SetpointMsg& m) {
  setpoint = m;
  if (setpoints > 0) largest_setpoint_gap_s = std::max(largest_setpoint_gap_s, pump_t_ - setpoint_at);
  setpoint_at = pump_t_;
  ++setpoints;
}

void BusVehicle::on(const protocol::Heartbeat& m) {
  heartbeat = m;
  heartbeat_at = pump_t_;
  ++heartbeats;
}

void BusVehicle::on(const protocol::PlannerStatus& m) {
  status = m;
  ++statuses;
}

bool BusVehicle::wait_for_node(double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  CanFrame f;
  while (std::chrono::steady_clock::now() < until) {
    if (port_.receive(f, 50'000'000) != hal::CanResult::kOk) continue;
    count(f);
    if (f.id == protocol::kHeartbeatId) return true;
  }
  return false;
}

double BusVehicle::load_percent(double duration_s) const {
  double busy = 0.0;
  for (const auto& entry : counts_) busy += entry.second.busy_s;
  return 100.0 * busy / duration_s;
}

nlohmann::json BusVehicle::statistics(double duration_s) const {
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [id, c] : counts_) {
    const protocol::MessageDef* def = protocol::find_message(id);
    char name[32];
    std::snprintf(name, sizeof name, "0x%03X", id);
    per[def ? def->name : name] = c.frames / duration_s;
  }
  return {{"frames_per_s", per},
          {"bus_load_percent", load_percent(duration_s)},
          {"bit_rates", "1 Mbit/s nominal, 5 Mbit/s data (BRS); stuff bits not counted"},
          {"largest_setpoint_gap_ms", largest_setpoint_gap_s * 1e3},
          {"setpoint_gap_resolution_ms", 2.5},
          {"send_failures", send_failures_},
          {"injected_faults", {{"dropped_to_node", dropped_tx}, {"dropped_to_vehicle", dropped_rx},
                               {"corrupted", corrupted}, {"flood_frames", flooded}}}};
}

void BusVehicle::count(const CanFrame& f) {
  Count& c = counts_[f.id];
  ++c.frames;
  c.busy_s += protocol::frame_time_s(f, 1e6, 5e6);
}

bool BusVehicle::lose() { return faults_.drop > 0 && unit_(rng_) < faults_.drop; }

// One of four kinds of damage, in turn at random.
void BusVehicle::damage(CanFrame& f) {
  static constexpr std::uint8_t kShorter[] = {8, 12, 16, 20, 24, 32, 48};
  switch (rng_() % 4) {
    case 0: f.data[rng_() % (f.len - 4)] ^= static_cast<std::uint8_t>(1u << (rng_() % 8)); break;  // payload bit
    case 1: f.data[f.len - 1 - rng_() % 4] ^= static_cast<std::uint8_t>(1u << (rng_() % 8)); break;  // CRC bit
    case 2: {  // a valid CAN FD length, but not this message's
      std::uint8_t len = kShorter[rng_() % (sizeof kShorter)];
      if (len >= f.len) len = 8;
      f.len = len;
      break;
    }
    default: f.id = 0x400 + static_cast<std::uint32_t>(rng_() % 0x100); break;  // an identifier no message has
  }
}

void BusVehicle::send(CanFrame f) {
  if (lose()) {  // lost on its way to the node
    ++dropped_tx;
    return;
  }
  if (faults_.corrupt > 0 && unit_(rng_) < faults_.corrupt) {
    damage(f);
    ++corrupted;
  }
  put(f);
}

void BusVehicle::put(const CanFrame& f) {
  // vcan never refuses for long: wait a little rather than lose the frame.
  for (int attempt = 0; attempt < 50; ++attempt) {
    const hal::CanResult r = port_.send(f);
    if (r == hal::CanResult::kOk) {
      count(f);
      return;
    }
    if (r != hal::CanResult::kWouldBlock) break;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ++send_failures_;
}

}  // namespace dqp::sim
