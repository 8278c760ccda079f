#include <dqp/sim/bus_vehicle.hpp>

#include <chrono>
#include <cstdio>
#include <thread>

#include <dqp/hal/clock.hpp>
#include <dqp/protocol/dispatch.hpp>

namespace dqp::sim {

namespace {

using protocol::Direction;

CanFrame land_command() {
  CanFrame f;
  (void)protocol::encode(protocol::MissionCommand{99, protocol::CommandAction::kLand, 0, 0, Vec3::Zero()}, f);
  return f;
}

}  // namespace

BusVehicle::BusVehicle(hal::CanPort& port, const BusFaults& faults, const BusAuthentication& auth)
    : port_(port), faults_(faults), rng_(faults.seed * 7919 + 17) {
  if (!auth.key) return;
  const std::int64_t now = hal::utc_now_us();
  sealer_.emplace(*auth.key, Direction::kVehicleToNode);
  verifier_.emplace(*auth.key, Direction::kNodeToVehicle, now, static_cast<std::int64_t>(auth.clock_skew_s * 1e6));
  if (faults.attack_at < 0) return;
  protocol::BusKey rogue;
  for (auto& b : rogue.bytes) b = static_cast<std::uint8_t>(rng_());
  rogue_.emplace(rogue, Direction::kVehicleToNode);
  // A land the rogue recorded before this mission (sealed with the bus key
  // now, never sent): authentic, and older than anything the node takes.
  captured_land_ = land_command();
  (void)sealer_->seal(*captured_land_, now);
}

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
  if (protocol::encode(c, f) != Status::kOk) return;
  seal(f);
  if (c.action == protocol::CommandAction::kStart && !captured_start_) captured_start_ = f;  // what a rogue records
  transmit(f);
}

void BusVehicle::send_forged(CanFrame f) {
  (void)rogue_->seal(f, hal::utc_now_us());
  put(f);
  ++attack_forged;
}

void BusVehicle::attack(double t) {
  if (!rogue_ || t < faults_.attack_at) return;
  if (attack_stage_ == 0) {
    attack_stage_ = 1;
    CanFrame f;
    (void)protocol::encode(protocol::MissionCommand{200, protocol::CommandAction::kGoto, 0, 1, faults_.attack_goal}, f);
    send_forged(f);
    put(f);  // unsigned: what an insecure sender sends (its MAC is all zeros)
    ++attack_forged;
    (void)protocol::encode(protocol::VehicleState{t, faults_.attack_goal, Vec3::Zero(), 0.0}, f);
    send_forged(f);
    // A scan of a wall across the vehicle's way: a forged META and its segments.
    Scan wall;
    wall.beams = 360;
    wall.angle_min = -M_PI;
    wall.angle_increment = 2 * M_PI / 360;
    wall.range_max = 10;
    for (int i = 0; i < wall.beams; ++i) wall.ranges[i] = 0.6f;
    std::size_t n = 0;
    if (protocol::scan_to_frames(wall, 777, frames_, protocol::kMaxScanFrames, n) == Status::kOk) {
      for (std::size_t i = 0; i < n; ++i) send_forged(frames_[i]);
      attack_forged_segments += static_cast<long>(n) - 1;
    }
    attack_flood_until_ = t;
  }
  if (attack_stage_ == 1) forged_state_flood(t);
  if (attack_stage_ == 1 && t >= faults_.attack_at + 1.0) {
    attack_stage_ = 2;
    for (const std::optional<CanFrame>& f : {captured_start_, captured_land_})
      if (f) {
        put(*f);
        ++attack_replayed;
      }
  }
}

// Forged vehicle states at the bus's full rate: each one costs the node a MAC.
void BusVehicle::forged_state_flood(double t) {
  CanFrame f;
  (void)protocol::encode(protocol::VehicleState{t, faults_.attack_goal, Vec3::Zero(), 0.0}, f);
  const double each = protocol::frame_time_s(f, 1e6, 5e6);
  for (; attack_flood_until_ + each <= t; attack_flood_until_ += each) send_forged(f);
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
    if (verifier_) {
      const protocol::Verdict v = verifier_->verify(f);
      if (v == protocol::Verdict::kForged) ++refused_unauthentic;
      if (protocol::stale(v)) ++refused_stale;
      if (v == protocol::Verdict::kForged || protocol::stale(v)) continue;  // never obeyed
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

bool BusVehicle::wait_for_node(double seconds, const std::function<void()>& while_waiting) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  CanFrame f;
  while (std::chrono::steady_clock::now() < until) {
    if (while_waiting) while_waiting();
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
                               {"corrupted", corrupted}, {"flood_frames", flooded}}},
          {"authentication", {{"keyed", sealer_.has_value()}, {"refused_unauthentic", refused_unauthentic},
                              {"refused_stale", refused_stale}}},
          {"attack", {{"forged_frames", attack_forged}, {"forged_scan_segments", attack_forged_segments},
                      {"replayed_frames", attack_replayed}}}};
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

void BusVehicle::seal(CanFrame& f) {
  if (sealer_ && protocol::find_message(f.id)->authenticated()) (void)sealer_->seal(f, hal::utc_now_us());
}

// Sealed before the bus can lose or damage it: what reaches the node is a
// sealed frame, or a damaged one.
void BusVehicle::send(CanFrame f) {
  seal(f);
  transmit(f);
}

void BusVehicle::transmit(const CanFrame& sealed) {
  CanFrame f = sealed;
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
