#include "dqp/node/node_loop.hpp"

#include <algorithm>
#include <cmath>

namespace dqp {

using protocol::CommandAction;
using protocol::NodeMode;

namespace {

// Periodic outputs fire on a fixed grid of node time; a caller that steps at
// exactly the period (the simulator) must not miss a tick to rounding.
constexpr double kTimeSlack = 1e-6;

bool due(double now, double& next, double period) {
  if (now + kTimeSlack < next) return false;
  next += period;
  if (next < now) next = now + period;  // fell behind (a stall): no burst of catch-up frames
  return true;
}

}  // namespace

void NodeLoop::configure(NodeStorage& storage, Planner& planner, PathRefiner& refiner, PlanExecutor& executor,
                         const Clock* clock, const NodeParams& params) {
  storage_ = &storage;
  planner_ = &planner;
  refiner_ = &refiner;
  executor_ = &executor;
  clock_ = clock;
  params_ = params;
  mode_ = resume_mode_ = NodeMode::kIdle;
  started_ = have_state_ = false;
  waypoint_count_ = waypoint_ = 0;
  incoming_seq_ = -1;
  incoming_mask_ = 0;
  faults_ = 0;
  failsafe_entries_ = 0;
  start_time_ = -1.0;
  heartbeats_ = 0;
  scans_ = setpoints_ = 0;
}

void NodeLoop::step(double now, VehicleLink& vehicle, RangeSensor& sensor) {
  if (start_time_ < 0) {
    start_time_ = now;
    next_setpoint_ = next_status_ = next_heartbeat_ = now;
    scan_at_ = now;
  }
  protocol::VehicleState s;
  while (vehicle.poll_state(s)) {
    if (!have_state_) {
      hold_point_ = s.position;  // idle: hold where the vehicle is
      hold_yaw_ = s.yaw;
    }
    state_ = s;
    have_state_ = true;
    state_at_ = now;
  }
  Scan& scan = storage_->scan;
  while (sensor.poll(now, scan)) {
    if (started_) storage_->mission.on_scan(scan);
    else integrate_scan(storage_->map, scan);  // the map grows before the mission starts too
    scan_at_ = now;
    ++scans_;
  }
  protocol::MissionCommand c;
  while (vehicle.poll_command(c)) take_command(now, c);
  check_inputs(now);

  if (have_state_ && due(now, next_setpoint_, params_.setpoint_period_s)) {
    vehicle.send_setpoint(next_setpoint(now));
    ++setpoints_;
  }
  if (due(now, next_heartbeat_, params_.heartbeat_period_s)) {
    protocol::Heartbeat hb;
    hb.uptime_s = std::clamp(now - start_time_, 0.0, 4294967.0);
    hb.counter = heartbeats_++;
    hb.mode = mode_;
    vehicle.send_heartbeat(hb);
  }
  if (due(now, next_status_, params_.status_period_s)) send_status(vehicle);
}

void NodeLoop::take_command(double now, const protocol::MissionCommand& c) {
  switch (c.action) {
    case CommandAction::kGoto: {
      if (c.seq != incoming_seq_ || c.count != incoming_count_) {
        incoming_seq_ = c.seq;
        incoming_count_ = c.count;
        incoming_mask_ = 0;
      }
      incoming_[c.index] = c.point;
      incoming_mask_ |= 1u << c.index;
      const std::uint32_t full = incoming_count_ >= 32 ? 0xFFFFFFFFu : (1u << incoming_count_) - 1u;
      if (incoming_mask_ != full) return;
      // A complete list: it replaces the mission's goals at once.
      std::copy(incoming_, incoming_ + incoming_count_, waypoints_);
      waypoint_count_ = incoming_count_;
      waypoint_ = 0;
      command_seq_ = c.seq;
      incoming_seq_ = -1;
      if (mode_ == NodeMode::kFlying)
        storage_->mission.retarget(now, state_.position, state_.velocity, waypoints_[0]);
      return;
    }
    case CommandAction::kStart:
      command_seq_ = c.seq;
      start_or_resume(now);
      return;
    case CommandAction::kHold:
    case CommandAction::kLand:
      command_seq_ = c.seq;
      land_at_ = now;
      if (mode_ == NodeMode::kFailsafe) {
        resume_mode_ = c.action == CommandAction::kHold ? NodeMode::kHolding : NodeMode::kLanding;
        return;
      }
      hold_here(c.action == CommandAction::kHold ? NodeMode::kHolding : NodeMode::kLanding);
      return;
  }
}

void NodeLoop::start_or_resume(double now) {
  if (!have_state_ || waypoint_count_ == 0) return;  // nothing to fly to yet
  if (mode_ == NodeMode::kFailsafe) {
    resume_mode_ = NodeMode::kFlying;
    return;
  }
  Mission& m = storage_->mission;
  mode_ = NodeMode::kFlying;
  if (!started_) {
    started_ = true;
    scan_at_ = std::max(scan_at_, now - params_.input_timeout_s / 2);
    (void)m.begin(storage_->map, *planner_, *refiner_, storage_->work, params_.refine, state_.position,
                  waypoints_[waypoint_], params_.mission, clock_, executor_, &storage_->plan_map);
  } else {
    m.retarget(now, state_.position, state_.velocity, waypoints_[waypoint_]);
  }
  if (m.state() == MissionState::kFailed) hold_here(NodeMode::kFailed);
}

void NodeLoop::hold_here(NodeMode mode) {
  if (have_state_) {
    hold_point_ = state_.position;
    hold_yaw_ = state_.yaw;
  }
  mode_ = mode;
}

void NodeLoop::check_inputs(double now) {
  const bool state_ok = have_state_ && now - state_at_ <= params_.input_timeout_s;
  const NodeMode flying_mode = mode_ == NodeMode::kFailsafe ? resume_mode_ : mode_;
  const bool scan_ok = flying_mode != NodeMode::kFlying || now - scan_at_ <= params_.input_timeout_s;
  faults_ = static_cast<std::uint8_t>((faults_ & ~(protocol::kFaultStateTimeout | protocol::kFaultScanTimeout)) |
                                      (have_state_ && !state_ok ? protocol::kFaultStateTimeout : 0) |
                                      (!scan_ok ? protocol::kFaultScanTimeout : 0));
  if (!have_state_) return;
  if (mode_ != NodeMode::kFailsafe && (!state_ok || !scan_ok)) {
    // Hold where the vehicle was last known to be, at once (not at the next
    // setpoint tick), until both inputs are back.
    resume_mode_ = mode_;
    hold_point_ = state_.position;
    hold_yaw_ = state_.yaw;
    mode_ = NodeMode::kFailsafe;
    ++failsafe_entries_;
    next_setpoint_ = now;
    return;
  }
  if (mode_ == NodeMode::kFailsafe && state_ok && scan_ok) {
    mode_ = resume_mode_;
    if (mode_ == NodeMode::kFlying)  // replan from where the vehicle is now
      storage_->mission.retarget(now, state_.position, state_.velocity, waypoints_[waypoint_]);
    else if (mode_ == NodeMode::kHolding || mode_ == NodeMode::kLanding)
      hold_here(mode_);
  }
}

protocol::SetpointMsg NodeLoop::next_setpoint(double now) {
  protocol::SetpointMsg out;
  out.time_s = now;
  if (mode_ == NodeMode::kFlying) {
    Mission& m = storage_->mission;
    const Setpoint sp = m.update(now, state_.position, state_.velocity);
    if (m.state() == MissionState::kReached) {
      if (waypoint_ + 1 < waypoint_count_) {
        ++waypoint_;
        m.retarget(now, state_.position, state_.velocity, waypoints_[waypoint_]);
      } else {
        hold_here(NodeMode::kReached);
        hold_point_ = sp.position;
      }
    } else if (m.state() == MissionState::kFailed) {
      hold_here(NodeMode::kFailed);
    }
    if (mode_ == NodeMode::kFlying) {
      out.position = sp.position;
      out.velocity = sp.velocity;
      out.yaw = sp.yaw;
      return out;
    }
  }
  out.position = hold_point_;
  out.velocity = Vec3::Zero();
  out.yaw = hold_yaw_;
  if (mode_ == NodeMode::kLanding) {
    const double z = hold_point_.z() - params_.land_speed * (now - land_at_);
    out.position.z() = std::max(0.0, z);
    if (z > 0) out.velocity.z() = -params_.land_speed;
  }
  return out;
}

void NodeLoop::send_status(VehicleLink& vehicle) {
  const Mission& m = storage_->mission;
  const LinkCounters link = vehicle.counters();
  protocol::PlannerStatus s;
  s.mode = mode_;
  const PlanEvent& e = m.last_plan_event();
  const bool planned = started_ && m.plans() > 0;
  s.faults = static_cast<std::uint8_t>(faults_ | (link.bus_fault ? protocol::kFaultBus : 0) |
                                       (planned && !e.ok ? protocol::kFaultPlanFailed : 0) |
                                       (planned && e.deadline_cut ? protocol::kFaultDeadline : 0));
  s.plans = static_cast<std::uint16_t>(started_ ? m.plans() : 0);
  s.last_plan_ms = planned ? std::min(e.plan_ms, 6553.0) : 0.0;
  s.last_episodes = static_cast<std::uint16_t>(planned ? std::min(e.episodes, 65535) : 0);
  s.deadline_overruns = static_cast<std::uint16_t>(started_ ? m.deadline_overruns() : 0);
  s.waypoint = static_cast<std::uint8_t>(waypoint_);
  s.command_seq = command_seq_;
  s.rejected_frames = link.rejected_frames;
  s.dropped_scans = link.dropped_scans;
  s.scans = static_cast<std::uint16_t>(scans_);
  vehicle.send_status(s);
}

}  // namespace dqp
