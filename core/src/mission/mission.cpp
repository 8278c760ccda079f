#include <dqp/mission/mission.hpp>

#include <algorithm>
#include <cmath>

namespace dqp {

namespace {

// How far along the trajectory (arc length) the vehicle's place may advance in
// one update. Small on purpose: a trajectory that doubles back around a wall
// end passes close to itself, and a wide search would jump to the far leg and
// steer the vehicle straight through the wall (seen in development).
constexpr double kSearchArc = 1.0;
// Samples further along tried as the start of a replan when the first choice
// lies too close to an obstacle just seen.
constexpr std::size_t kSafeStartSamples = 60;
// Arc length over which the speed governor spreads the heading change where a
// new trajectory joins the vehicle's motion: a reversal is flown at walking
// pace, a small kink barely slows it.
constexpr double kJoinTurnArc = 0.5;

double wrapped_turn(double from, double to) {
  return std::fabs(std::remainder(to - from, 2.0 * M_PI));
}

}  // namespace

Vec3 Mission::flat(const Vec3& p) const {
  if (map_->is_3d()) return p;
  return {p.x(), p.y(), map_->geometry().origin.z()};
}

Status Mission::begin(GridMap& map, Planner& planner, PathRefiner& refiner, PlanOutput& work, const RefineParams& refine,
                      const Vec3& start, const Vec3& goal, const MissionParams& params, const Clock* clock,
                      PlanExecutor* executor, GridMap* plan_map) {
  map_ = &map;
  planner_ = &planner;
  refiner_ = &refiner;
  work_ = &work;
  refine_ = refine;
  params_ = params;
  clock_ = clock;
  executor_ = executor ? executor : &inline_executor_;
  plan_map_ = plan_map ? plan_map : &map;
  goal_ = flat(goal);
  state_ = MissionState::kFlying;
  failure_ = "";
  active_.clear();
  end_ = 0;
  has_pending_ = false;
  job_running_ = false;
  plan_requested_ = false;
  from_vehicle_next_ = false;
  progress_ = 0;
  progress_s_ = 0.0;
  map_changed_ = false;
  plans_ = 0;
  plans_taken_ = 0;
  deadline_overruns_ = 0;
  new_obstacles_ = 0;
  blocked_since_ = -1.0;
  freed_since_try_ = false;
  plan_ms_min_ = plan_ms_max_ = plan_ms_sum_ = 0.0;
  tight_next_ = job_tight_ = false;
  pending_tight_ = active_tight_ = false;
  pending_unchecked_ = active_unchecked_ = 0;
  map.update_layers();
  start_plan(0.0, start, Vec3::Zero(), 0);
  if (!collect_plan()) return Status::kOk;  // a planner thread is still at it
  if (tight_next_ && !has_pending_ && state_ != MissionState::kFailed) {  // no path with the margin: again without
    start_plan(0.0, start, Vec3::Zero(), 0);
    if (!collect_plan()) return Status::kOk;
  }
  adopt_pending(pending_ready_t_, start);  // the first plan is waited for on the ground
  return state_ == MissionState::kFailed ? last_event_.status : Status::kOk;
}

ScanUpdate Mission::on_scan(const Scan& scan) {
  const ScanUpdate u = integrate_scan(*map_, scan);
  new_obstacles_ += u.new_occupied;
  if (u.new_obstacle_points > 0) map_changed_ = true;  // a new cell, or more of an obstacle in one
  if (u.freed > 0) freed_since_try_ = true;
  return u;
}

void Mission::retarget(double t, const Vec3& position, const Vec3& velocity, const Vec3& goal) {
  if (map_ == nullptr) return;
  goal_ = flat(goal);
  state_ = MissionState::kFlying;
  failure_ = "";
  has_pending_ = false;  // planned for the old goal
  plan_requested_ = true;
  blocked_since_ = -1.0;
  // A running job (for the old goal) is left to update(), which takes it and
  // plans again: plans are taken only there and right after they start, the
  // points a replay of the bus log can reproduce (setpoints count them).
  if (job_running_) return;
  start_plan(t, position, velocity, end_);
  if (collect_plan()) adopt_pending(t, position);
}

void Mission::start_plan(double t, const Vec3& position, const Vec3& velocity, std::size_t blocked) {
  // Where to start: where braking on the current trajectory ends (the vehicle
  // flies there first, so its momentum never carries it off a checked
  // trajectory), or a little further if that point is too close to a new
  // obstacle. When it cannot stop before the blockage: from the vehicle itself,
  // then from samples ahead if the vehicle is already too close.
  const double speed = map_->is_3d() ? velocity.norm() : velocity.head<2>().norm();
  const std::size_t stop = stopping_sample(speed, blocked);
  PlanJob& job = job_;
  job.start_count = 0;
  auto add_start = [&](std::size_t commit) {
    if (job.start_count >= PlanJob::kMaxStarts) return;
    job_commits_[job.start_count] = commit;
    job.starts[job.start_count++] = commit == kFromVehicle ? flat(position) : active_[commit].position;
  };
  if (from_vehicle_next_) add_start(kFromVehicle);
  if (stop != kFromVehicle)
    for (std::size_t k = stop; k < blocked && k < stop + kSafeStartSamples; ++k) add_start(k);
  if (!from_vehicle_next_) add_start(kFromVehicle);
  from_vehicle_next_ = false;
  for (std::size_t k = progress_; k < end_ && k < progress_ + kSafeStartSamples; ++k) add_start(k);
  // Until the new trajectory takes effect the vehicle brakes to a stop where
  // it will most likely join (or before the blockage), not into the obstacle.
  if (!active_.empty()) end_ = std::min(end_, (stop == kFromVehicle ? blocked - 1 : stop) + 1);

  if (plan_map_ != map_) *plan_map_ = *map_;  // the planner's snapshot; scans go on into the live map
  job_tight_ = tight_next_ && plan_map_ != map_ && plan_map_->set_robot_radius(params_.tight_radius) == Status::kOk;
  tight_next_ = false;
  if (job_tight_) plan_map_->update_layers();
  job.map = plan_map_;
  job.planner = planner_;
  job.refiner = refiner_;
  job.out = work_;
  job.refine = refine_;
  job.goal = goal_;
  job.seed = params_.seed + 7919ULL * static_cast<std::uint64_t>(plans_);
  job.max_attempts = params_.max_plan_attempts;
  job.clock = clock_;
  job.deadline = Deadline{};
  if (clock_ != nullptr && params_.plan_deadline_ms > 0)
    job.deadline = Deadline{clock_, clock_->now_ns() + static_cast<std::int64_t>(params_.plan_deadline_ms * 1e6)};
  job_t_ = t;
  job_velocity_ = velocity;
  plan_requested_ = false;
  job_running_ = true;
  executor_->start(job);
}

bool Mission::collect_plan() {
  if (!job_running_ || !executor_->finished()) return false;
  job_running_ = false;
  ++plans_taken_;
  finish_plan();
  return true;
}

void Mission::finish_plan() {
  const PlanJob& job = job_;
  plans_ += job.attempts;
  const double ms = job.plan_ms;
  plan_ms_min_ = plans_ == job.attempts ? ms : std::min(plan_ms_min_, ms);
  plan_ms_max_ = std::max(plan_ms_max_, ms);
  plan_ms_sum_ += ms * job.attempts;
  if (job.deadline_cut) ++deadline_overruns_;
  Status st = job.status;
  const std::size_t commit = job_commits_[job.used_start];
  const Vec3 from = job.starts[job.used_start];
  if (job.goal != goal_) {
    plan_requested_ = true;  // the goal changed while it planned: plan again
    last_event_ = {job_t_, ms, from, false, st, job.deadline_cut, job.out->report.episodes};
    return;
  }
  if (st == Status::kOk && !build_pending(commit, job_velocity_)) st = Status::kCapacityExceeded;
  const bool margin_in_the_way = st == Status::kNoPath || st == Status::kStartInvalid || st == Status::kGoalInvalid;
  if (margin_in_the_way && !job.deadline_cut && !job_tight_ && plan_map_ != map_ && params_.tight_radius > 0.0 &&
      params_.tight_radius < map_->safety().robot_radius) {
    // No path keeps the margin (or the vehicle or goal is within it): try the
    // robot's own radius before giving up.
    tight_next_ = true;
    plan_requested_ = true;
    return;
  }
  last_event_ = {job_t_, ms, from, st == Status::kOk, st, job.deadline_cut, job.out->report.episodes};
  if (st == Status::kOk) {
    has_pending_ = true;
    blocked_since_ = -1.0;
    // The part kept of the active trajectory, up to where the vehicle joins
    // the new plan, was planned before the latest scans: where they came
    // within its check radius it is flown tight; where even the robot's own
    // radius is gone (the vehicle is already that close: a LIDAR return a
    // noise sigma nearer than the last) it is flown out of unchecked, since
    // every replan would keep it again.
    const std::size_t kept = commit != kFromVehicle ? commit - progress_ + 1 : 0;
    const bool blocked = kept > 0 && first_blocked(pending_, 0, kept, check_radius(false)) < kept;
    pending_tight_ = job_tight_ || blocked;
    // Clear at the check radius is clear at the smaller tight one: look again only when blocked.
    pending_unchecked_ = blocked && first_blocked(pending_, 0, kept, check_radius(true)) < kept ? kept - 1 : 0;
    pending_ready_t_ = job_t_ + params_.plan_latency_s + (params_.charge_plan_time ? ms * 1e-3 : 0.0);
    return;
  }
  if (st == Status::kNoPath && job.deadline_cut) {
    // Out of time before any path: hold where the old trajectory stops and try again.
    plan_requested_ = true;
    return;
  }
  // No path, or no safe start (a mover that passed close marked cells beside
  // the vehicle): hold while the scans free what has gone.
  if ((st == Status::kNoPath || st == Status::kStartInvalid) && hold_for_passage(job_t_)) return;
  state_ = MissionState::kFailed;
  switch (st) {
    case Status::kGoalInvalid: failure_ = "the goal lies inside an obstacle (or within the robot radius of one)"; break;
    case Status::kStartInvalid:
      failure_ = "the vehicle is closer to an obstacle than the robot radius and no safe point is near";
      break;
    case Status::kCapacityExceeded:
      failure_ = "the path to the goal is longer than the board's path capacity (max_path cells): plan at a coarser "
                 "resolution or give a nearer goal";
      break;
    default: failure_ = "no path to the goal in the known map (unknown space counted as free)"; break;
  }
}

bool Mission::hold_for_passage(double t) {
  if (params_.blocked_wait_s <= 0.0) return false;
  if (blocked_since_ < 0.0) blocked_since_ = t;
  freed_since_try_ = false;
  return t - blocked_since_ < params_.blocked_wait_s;
}

std::size_t Mission::stopping_sample(double speed, std::size_t blocked) const {
  if (active_.empty()) return kFromVehicle;
  const double stop_s = active_[progress_].s + speed * speed / (2.0 * params_.brake_decel) + params_.lookahead_m;
  for (std::size_t k = progress_; k < blocked && k < end_; ++k)
    if (active_[k].s >= stop_s) return k;
  return kFromVehicle;
}

bool Mission::build_pending(std::size_t commit, const Vec3& velocity) {
  const Vector<TrajectorySample>& plan = work_->trajectory;
  pending_.clear();
  double joined_heading = 0.0;
  bool moving = false;
  if (commit != kFromVehicle) {
    const double base = active_[progress_].s;
    for (std::size_t k = progress_; k <= commit; ++k) {
      TrajectorySample sample = active_[k];
      sample.s -= base;
      if (!pending_.push_back(sample)) return false;
    }
    joined_heading = active_[commit].heading;
    moving = true;
  } else if (velocity.head<2>().norm() > params_.min_speed) {
    joined_heading = std::atan2(velocity.y(), velocity.x());
    moving = true;
  }
  const std::size_t join = commit != kFromVehicle ? pending_.size() - 1 : 0;
  const double offset = pending_.empty() ? 0.0 : pending_.back().s;
  // The plan starts at the commit sample: its first sample is already there.
  for (std::size_t k = commit != kFromVehicle ? 1 : 0; k < plan.size(); ++k) {
    TrajectorySample sample = plan[k];
    sample.s += offset;
    if (!pending_.push_back(sample)) return false;
  }
  if (moving && !plan.empty()) {
    TrajectorySample& j = pending_[join];
    j.curvature = std::max(std::fabs(j.curvature), wrapped_turn(joined_heading, plan.front().heading) / kJoinTurnArc);
  }
  return true;
}

bool Mission::adopt_pending(double t, const Vec3& position) {
  if (!has_pending_ || t < pending_ready_t_) return false;
  adopt(pending_, position);
  active_tight_ = pending_tight_;
  active_unchecked_ = pending_unchecked_;
  has_pending_ = false;
  return true;
}

void Mission::adopt(const Trajectory& t, const Vec3& position) {
  active_.assign(t);
  end_ = active_.size();
  progress_ = 0;
  progress_ = nearest_ahead(active_, 0, end_, position);
  progress_s_ = active_.empty() ? 0.0 : active_[progress_].s;
  map_changed_ = true;  // seen obstacles may have arrived while it was planned
}

std::size_t Mission::nearest_ahead(const Vector<TrajectorySample>& t, std::size_t from, std::size_t end, const Vec3& p) const {
  if (t.empty() || end == 0) return 0;
  from = std::min(from, end - 1);
  const Vec3 q = flat(p);
  std::size_t best = from;
  double best_d = (t[from].position - q).squaredNorm();
  for (std::size_t k = from + 1; k < end && t[k].s <= t[from].s + kSearchArc; ++k) {
    const double d = (t[k].position - q).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

double Mission::check_radius(bool tight) const {
  const double planned = map_->safety().robot_radius;
  const double own = params_.tight_radius;
  if (!(own > 0.0 && own < planned)) return planned;  // no margin to spend
  return tight ? own : 0.5 * (own + planned);
}

std::size_t Mission::first_blocked(const Vector<TrajectorySample>& t, std::size_t from, std::size_t end, double radius) const {
  for (std::size_t k = from + 1; k < end; ++k)
    if (!map_->segment_clear(t[k - 1].position, t[k].position, radius)) return k;
  return end;
}

std::size_t Mission::first_blocked() const {
  return first_blocked(active_, std::max(progress_, active_unchecked_), end_, check_radius(active_tight_));
}

double Mission::speed_at(std::size_t index) const {
  const double total = active_[end_ - 1].s;
  // A trajectory without the margin is flown slower: less tracking error where there is no room for it.
  double v = params_.cruise_speed * (active_tight_ ? params_.tight_speed_factor : 1.0);
  // Curves within the braking distance ahead limit the speed ...
  const double horizon = active_[index].s + v * v / (2.0 * params_.max_decel) + params_.lookahead_m;
  for (std::size_t k = index; k < end_ && active_[k].s <= horizon; ++k) {
    const double kappa = std::fabs(active_[k].curvature);
    if (kappa > 1e-6) v = std::min(v, std::sqrt(params_.max_lateral_accel / kappa));
  }
  // ... so does the goal ...
  const double remaining = std::max(0.0, total - active_[index].s);
  v = std::min(v, std::sqrt(2.0 * params_.max_decel * remaining));
  // ... and space no scan has seen yet: never faster than the vehicle could
  // stop before the trajectory enters it (an obstacle may be hiding there).
  for (std::size_t k = index; k < end_ && active_[k].s <= horizon; ++k) {
    CellCoord c;
    if (!map_->world_to_cell(active_[k].position, c) || map_->state(map_->index(c)) != CellState::kUnknown) continue;
    const double seen = active_[k].s - active_[index].s;
    v = std::min(v, std::max(params_.min_speed, std::sqrt(2.0 * params_.max_decel * seen)));
    break;
  }
  return v;
}

Setpoint Mission::update(double t, const Vec3& position, const Vec3& velocity) {
  Setpoint sp;
  sp.position = position;
  if (state_ != MissionState::kFlying) return sp;
  collect_plan();
  if (state_ != MissionState::kFlying) return sp;
  adopt_pending(t, position);
  if (!job_running_ && !has_pending_) {
    std::size_t blocked = end_;
    if (map_changed_) {
      map_changed_ = false;
      blocked = first_blocked();
    }
    // Holding for a passage: try again when cells were freed, and once more when the wait is over.
    if (blocked_since_ >= 0.0 && (freed_since_try_ || t - blocked_since_ >= params_.blocked_wait_s)) plan_requested_ = true;
    if (blocked < end_ || plan_requested_) {
      start_plan(t, position, velocity, blocked);
      if (collect_plan() && adopt_pending(t, position)) map_changed_ = false;  // planned on the map as it is now
      if (state_ != MissionState::kFlying) return sp;
    }
  }
  if (end_ == 0) {  // no trajectory yet: the first plan is still running
    sp.position = flat(position);
    if (!map_->is_3d()) sp.position.z() = params_.flight_height;
    return sp;
  }
  progress_ = nearest_ahead(active_, progress_, end_, position);
  progress_s_ = active_[progress_].s;
  const Vec3 to_goal = goal_ - flat(position);
  if (to_goal.norm() < params_.goal_tolerance) {
    state_ = MissionState::kReached;
    sp.position = flat(position);
  }
  std::size_t target = progress_;
  while (target + 1 < end_ && active_[target].s < progress_s_ + params_.lookahead_m) ++target;
  const TrajectorySample& s = active_[target];
  const double speed = state_ == MissionState::kReached ? 0.0 : speed_at(progress_);
  const Vec3 tangent(std::cos(s.heading), std::sin(s.heading), 0.0);
  sp.position = s.position;
  sp.velocity = tangent * speed;
  sp.yaw = s.heading;
  if (!map_->is_3d()) sp.position.z() = params_.flight_height;
  return sp;
}

}  // namespace dqp
