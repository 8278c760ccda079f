#include <dqp/node/node_loop.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dqp {

using protocol::CommandAction;
using protocol::NodeMode;

namespace {

// Inputs and outputs that fall on the same instant: the inputs come first,
// also when rounding puts them a hair after (the simulator steps on the grid).
constexpr double kTimeSlack = 1e-6;
constexpr double kNever = std::numeric_limits<double>::infinity();
// m/s a setpoint may ask beyond the vehicle's speed while it picks up
// speed again after the reflex braked.
constexpr double kReleaseStep = 0.3;
// m from the trajectory beyond which a vehicle the reflex lets go plans
// again from where it is.
constexpr double kOffTrajectory = 0.2;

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
  started_ = have_state_ = start_pending_ = false;
  waypoint_count_ = waypoint_ = 0;
  incoming_seq_ = -1;
  incoming_mask_ = 0;
  faults_ = 0;
  failsafe_entries_ = 0;
  start_time_ = -1.0;
  setpoint_k_ = heartbeat_k_ = status_k_ = 0;
  setpoint_now_ = false;
  heartbeats_ = 0;
  scans_ = setpoints_ = 0;
  storage.reflex.configure(params.reflex);
  reflex_brakes_ = 0;
  braking_ = releasing_ = rejoining_ = false;
  refused_seen_ = 0;
  refused_at_ = -1e9;
}

double NodeLoop::next_timeout_s() const {
  if (!have_state_ || mode_ == NodeMode::kFailsafe) return kNever;
  double t = state_at_ + params_.input_timeout_s;
  if (mode_ == NodeMode::kFlying) t = std::min(t, scan_at_ + params_.scan_timeout_s);
  return t;
}

double NodeLoop::grid_time(std::uint64_t k, double period) const {
  return start_time_ + static_cast<double>(k) * period;
}

double NodeLoop::next_event_s() const {
  if (start_time_ < 0) return kNever;
  double t = std::min({grid_time(setpoint_k_, params_.setpoint_period_s), grid_time(heartbeat_k_, params_.heartbeat_period_s),
                       grid_time(status_k_, params_.status_period_s), next_timeout_s()});
  if (setpoint_now_) t = std::min(t, setpoint_now_at_);
  return t;
}

void NodeLoop::step(double now, VehicleLink& vehicle) {
  if (start_time_ < 0) {
    // The grid starts on a whole heartbeat period, which the first heartbeat
    // shows: a replay of the log finds the same grid.
    start_time_ = std::ceil(now / params_.heartbeat_period_s - kTimeSlack) * params_.heartbeat_period_s;
    scan_at_ = start_time_;
  }
  NodeInput in;
  for (;;) {
    const double event = next_event_s();
    while (vehicle.poll(std::min(event + kTimeSlack, now), in, storage_->scan)) take(in);
    const double due = next_event_s();  // an input may have moved a timeout
    if (due > now + kTimeSlack) return;
    run_due(due, vehicle);
  }
}

void NodeLoop::take(const NodeInput& in) {
  if (in.time_s < start_time_ - kTimeSlack) return;  // from before the node's time began
  switch (in.kind) {
    case NodeInput::Kind::kState:
      if (!have_state_) {
        hold_point_ = in.state.position;  // idle: hold where the vehicle is
        hold_yaw_ = in.state.yaw;
      }
      state_ = in.state;
      have_state_ = true;
      state_at_ = in.time_s;
      if (start_pending_) {
        start_pending_ = false;
        start_or_resume(in.time_s);
      }
      break;
    case NodeInput::Kind::kScan:
      storage_->reflex.take_scan(storage_->scan, &storage_->map);  // against the map before this scan
      if (started_) storage_->mission.on_scan(storage_->scan);
      else integrate_scan(storage_->map, storage_->scan);  // the map grows before the mission starts too
      scan_at_ = in.time_s;
      ++scans_;
      break;
    case NodeInput::Kind::kCommand:
      take_command(in.time_s, in.command);
      break;
  }
  check_inputs(in.time_s);
}

void NodeLoop::run_due(double t, VehicleLink& vehicle) {
  check_inputs(t);  // a timeout due now
  const bool grid_setpoint = grid_time(setpoint_k_, params_.setpoint_period_s) <= t + kTimeSlack;
  if (grid_setpoint) ++setpoint_k_;
  if (grid_setpoint || (setpoint_now_ && setpoint_now_at_ <= t + kTimeSlack)) {
    setpoint_now_ = false;
    if (have_state_) {
      vehicle.send_setpoint(next_setpoint(t));
      ++setpoints_;
    }
  }
  if (grid_time(heartbeat_k_, params_.heartbeat_period_s) <= t + kTimeSlack) {
    ++heartbeat_k_;
    protocol::Heartbeat hb;
    hb.time_s = std::clamp(t, 0.0, 4294967.0);
    hb.counter = heartbeats_++;
    hb.mode = mode_;
    hb.clock_origin_s = clock_origin_s_;
    vehicle.send_heartbeat(hb);
  }
  if (grid_time(status_k_, params_.status_period_s) <= t + kTimeSlack) {
    ++status_k_;
    send_status(t, vehicle);
  }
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
  if (waypoint_count_ == 0) return;  // nothing to fly to yet
  if (!have_state_) {
    start_pending_ = true;  // START came before the vehicle's first state: start with it
    return;
  }
  if (mode_ == NodeMode::kFailsafe) {
    resume_mode_ = NodeMode::kFlying;  // check_inputs flies when the inputs are back
    return;
  }
  fly_from_here(now);
}

void NodeLoop::fly_from_here(double now) {
  Mission& m = storage_->mission;
  mode_ = NodeMode::kFlying;
  // The first flight begins the mission (also when START came during a
  // failsafe hold); any later one replans from where the vehicle is now.
  if (!started_) {
    started_ = true;
    scan_at_ = std::max(scan_at_, now - params_.scan_timeout_s / 2);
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
  // Stale from the instant the timeout has passed (the loop runs that instant as an event).
  const bool state_ok = have_state_ && now - state_at_ < params_.input_timeout_s - kTimeSlack;
  const NodeMode flying_mode = mode_ == NodeMode::kFailsafe ? resume_mode_ : mode_;
  const bool scan_ok = flying_mode != NodeMode::kFlying || now - scan_at_ < params_.scan_timeout_s - kTimeSlack;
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
    setpoint_now_ = true;
    setpoint_now_at_ = now;
    return;
  }
  if (mode_ == NodeMode::kFailsafe && state_ok && scan_ok) {
    mode_ = resume_mode_;
    if (mode_ == NodeMode::kFlying)
      fly_from_here(now);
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
      out.plans_taken = static_cast<std::uint8_t>(m.plans_taken());
      apply_reflex(out);
      return out;
    }
  }
  braking_ = false;
  out.plans_taken = static_cast<std::uint8_t>(started_ ? storage_->mission.plans_taken() : 0);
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

void NodeLoop::apply_reflex(protocol::SetpointMsg& out) {
  const Mission& m = storage_->mission;
  const ReflexPath ahead{m.trajectory().data(), m.progress_index(), m.flyable_end()};
  const ReflexAction action = storage_->reflex.limit(state_.position, state_.velocity, ahead, out.position, out.velocity);
  const bool braking = action != ReflexAction::kNone;
  if (braking && !braking_) ++reflex_brakes_;
  // An obstacle in the corridor: plan round it; a moving object passes.
  if (action == ReflexAction::kBrake && !braking_) storage_->mission.request_replan();
  braking_ = braking;
  if (braking) {
    releasing_ = true;
    rejoining_ = false;
    return;
  }
  if (!releasing_) return;
  // Let go off the trajectory (it stepped aside, or braked across a bend):
  // the controller would pull it straight back, past whatever lies between.
  // It holds until a plan from where it is has run instead.
  if (!rejoining_ && off_trajectory()) {
    storage_->mission.request_replan(true);
    rejoining_ = true;
  }
  if (rejoining_ && (m.planning() || m.replan_requested())) {
    out.position = Vec3(state_.position.x(), state_.position.y(), out.position.z());
    out.velocity = Vec3::Zero();
    return;
  }
  // Back on the trajectory after a brake: the mission's setpoint speed is
  // that of a vehicle already moving; it is reached by a ramp, not a jump
  // (a jump from standstill overshoots the trajectory's next bend).
  const double asked = std::hypot(out.velocity.x(), out.velocity.y());
  const double ramp = std::hypot(state_.velocity.x(), state_.velocity.y()) + kReleaseStep;
  if (asked <= ramp) {
    releasing_ = false;
    return;
  }
  out.velocity *= ramp / asked;
}

bool NodeLoop::off_trajectory() const {
  const Mission& m = storage_->mission;
  if (m.flyable_end() == 0) return false;
  const Vec3 off = m.trajectory()[m.progress_index()].position - state_.position;
  return std::hypot(off.x(), off.y()) > kOffTrajectory;
}

void NodeLoop::send_status(double now, VehicleLink& vehicle) {
  const Mission& m = storage_->mission;
  const LinkCounters link = vehicle.counters();
  // The authentication fault stays up for a second after the last refusal.
  constexpr double kRefusalFaultHold_s = 1.0;
  if (const std::uint32_t refused = link.unauthentic_frames + link.stale_frames; refused != refused_seen_) {
    refused_seen_ = refused;
    refused_at_ = now;
  }
  const bool refusing = now - refused_at_ < kRefusalFaultHold_s;
  protocol::PlannerStatus s;
  s.mode = mode_;
  const PlanEvent& e = m.last_plan_event();
  const bool planned = started_ && m.plans() > 0;
  s.faults = static_cast<std::uint8_t>(faults_ | (link.bus_fault ? protocol::kFaultBus : 0) |
                                       (planned && !e.ok ? protocol::kFaultPlanFailed : 0) |
                                       (planned && e.deadline_cut ? protocol::kFaultDeadline : 0) |
                                       (refusing ? protocol::kFaultAuthentication : 0));
  s.plans = static_cast<std::uint16_t>(started_ ? m.plans() : 0);
  s.last_plan_ms = planned ? std::min(e.plan_ms, 6553.0) : 0.0;
  s.last_episodes = static_cast<std::uint16_t>(planned ? std::min(e.episodes, 65535) : 0);
  s.deadline_overruns = static_cast<std::uint16_t>(started_ ? m.deadline_overruns() : 0);
  s.waypoint = static_cast<std::uint8_t>(waypoint_);
  s.command_seq = command_seq_;
  s.rejected_frames = link.rejected_frames;
  s.dropped_scans = link.dropped_scans;
  s.scans = static_cast<std::uint16_t>(scans_);
  s.lost_frames = link.lost_frames;
  s.unauthentic_frames = link.unauthentic_frames;
  s.stale_frames = link.stale_frames;
  s.reflex_brakes = static_cast<std::uint16_t>(reflex_brakes_);
  vehicle.send_status(s);
}

}  // namespace dqp
