#include <dqp/node/reflex.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dqp {

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();
// Below this commanded speed (m/s) there is nothing to brake.
constexpr double kStill = 0.05;
constexpr double kYieldStep_s = 0.1;  // how finely the crossing is looked for
constexpr int kEscapeDirections = 16;  // ways out of a moving object's path tried
constexpr double kResumeMargin = 0.3;  // m added to the yield margin while yielding
// m off the trajectory before the line back to it is checked on its own.
constexpr double kJoinTolerance = 0.1;
// The way out is judged over this many yield horizons: within one, running
// ahead of a faster object can keep more room than stepping out of its way.
constexpr double kEscapeHorizons = 2.0;
constexpr double kPi = 3.14159265358979323846;

bool has_samples(const ReflexPath& path) { return path.samples != nullptr && path.from < path.end; }

// Where the vehicle is `ahead` metres on: along the path (staying at its
// end), or along the line.
Vec3 point_ahead(const Vec3& position, const Vec3& dir, const ReflexPath& path, double ahead) {
  if (!has_samples(path)) return position + dir * ahead;
  const double s = path.samples[path.from].s + ahead;
  std::size_t k = path.from;
  while (k + 1 < path.end && path.samples[k + 1].s <= s) ++k;
  return path.samples[k].position;
}

}  // namespace

void Reflex::configure(const ReflexParams& params) {
  params_ = params;
  points_ = 0;
  objects_.clear();
  yielding_ = false;
}

void Reflex::take_scan(const Scan& scan, const GridMap* map) {
  points_ = 0;
  const int beams = std::clamp(scan.beams, 0, Scan::kMaxBeams);
  for (int i = 0; i < beams; ++i) {
    const double r = scan.ranges[i];
    if (!(r > 0.0) || r >= scan.range_max) continue;  // a dropout, or nothing within range
    const double a = scan.yaw + scan.angle_min + i * scan.angle_increment;
    x_[points_] = static_cast<float>(scan.origin.x() + r * std::cos(a));
    y_[points_] = static_cast<float>(scan.origin.y() + r * std::sin(a));
    ++points_;
  }
  objects_.update(scan, map);
}

double Reflex::corridor_hit(const Vec3& position, const Vec3& dir, double reach) const {
  double hit = kNever;
  for (int i = 0; i < points_; ++i) {
    const double rx = x_[i] - position.x(), ry = y_[i] - position.y();
    const double ahead = rx * dir.x() + ry * dir.y();
    if (ahead <= 0.0) continue;
    const double side = std::fabs(rx * dir.y() - ry * dir.x());
    if (side >= reach) continue;
    // Where the corridor's round front first touches the point.
    hit = std::min(hit, ahead - std::sqrt(reach * reach - side * side));
  }
  return hit;
}

double Reflex::free_distance(const Vec3& position, const Vec3& dir, double side_margin) const {
  return std::max(corridor_hit(position, dir, params_.robot_radius + side_margin) - params_.stop_gap, 0.0);
}

double Reflex::free_distance(const Vec3& position, const ReflexPath& path) const {
  const double reach = params_.robot_radius + params_.side_margin;
  // Off the trajectory (a step aside, a gust), the controller pulls the
  // vehicle straight back to it: that line is the corridor's first part.
  Vec3 join = path.samples[path.from].position - position;
  join.z() = 0.0;
  const double join_length = join.norm();
  if (join_length > kJoinTolerance) {
    const double hit = corridor_hit(position, join / join_length, reach);
    if (hit < join_length) return std::max(hit - params_.stop_gap, 0.0);
  }
  // Only as far as braking from the fastest setpoint could take the vehicle.
  const double horizon = 10.0 * params_.reaction_s + 100.0 / (2.0 * params_.decel) + params_.stop_gap + reach;
  const double s0 = path.samples[path.from].s;
  for (std::size_t k = path.from; k < path.end && path.samples[k].s - s0 <= horizon; ++k) {
    const Vec3& c = path.samples[k].position;
    double nearest2 = kNever;
    for (int i = 0; i < points_; ++i) {
      const double dx = x_[i] - c.x(), dy = y_[i] - c.y();
      nearest2 = std::min(nearest2, dx * dx + dy * dy);
    }
    if (nearest2 < reach * reach) {
      return std::max(join_length + path.samples[k].s - s0 - std::sqrt(reach * reach - nearest2) - params_.stop_gap, 0.0);
    }
  }
  return kNever;
}

// Whether `o`, kept on its course, comes within `apart` of the vehicle at
// `where(t)` within the horizon.
// An object's course is known less well the further ahead it is looked at
// (it turns, stops, bounces back): the distance kept grows by this much a second.
constexpr double kCourseDoubt = 0.3;  // m/s
// How near (m between outlines) a moving object must be for the vehicle to
// take out of its setpoint whatever points toward it: a metre, or as far as
// the object goes in kKeepOff_s (it may turn toward the vehicle: a
// corner, a bounce), whichever is further.
constexpr double kKeepOff = 1.0;
constexpr double kKeepOff_s = 0.6;
constexpr double kBackOff = 0.3;  // m/s away from a nearby object coming closer

template <class Where>
bool crosses(const MovingObject& o, double apart, double horizon_s, Where where) {
  for (double t = 0.0; t <= horizon_s; t += kYieldStep_s) {
    const Vec3 between = where(t) - (o.position + o.velocity * t);
    if (std::hypot(between.x(), between.y()) < apart + kCourseDoubt * t) return true;
  }
  return false;
}

// The setpoint velocity without what it has toward a moving object near
// the vehicle (its outline within `near` of the vehicle's): true when it took some.
bool keep_off(const MovingObjects& objects, const Vec3& position, double robot_radius, double near, Vec3& velocity) {
  bool changed = false;
  for (int i = 0; i < objects.count(); ++i) {
    const MovingObject& o = objects[i];
    Vec3 towards = o.position - position;
    towards.z() = 0.0;
    const double gap = towards.norm() - o.radius - robot_radius;
    const double reach = std::max(near, kKeepOff_s * std::hypot(o.velocity.x(), o.velocity.y()));
    if (!o.moving || gap > reach || towards.norm() <= 0.0) continue;
    towards.normalize();
    // Coming closer: back off a little, so the vehicle's own lag never
    // carries it on toward the object.
    const double target = o.velocity.dot(towards) < 0.0 ? -kBackOff : 0.0;
    const double closing = velocity.dot(towards);
    if (closing <= target) continue;
    velocity += (target - closing) * towards;
    changed = true;
  }
  return changed;
}

// The room (m between outlines, less the course doubt) the vehicle keeps
// from every moving object over the horizon when it changes its velocity
// from `now` to `target` at the braking rate.
double Reflex::room_over_horizon(const Vec3& position, const Vec3& now, const Vec3& target) const {
  const Vec3 change = target - now;
  const double t_change = change.norm() / params_.decel;
  auto where = [&](double t) {
    const double t1 = std::min(t, t_change);
    const Vec3 v1 = t_change > 0.0 ? Vec3(now + change * (t1 / t_change)) : target;
    return Vec3(position + 0.5 * (now + v1) * t1 + target * (t - t1));
  };
  double room = kNever;
  for (int i = 0; i < objects_.count(); ++i) {
    const MovingObject& o = objects_[i];
    if (!o.moving) continue;
    for (double t = 0.0; t <= kEscapeHorizons * params_.yield_horizon_s; t += kYieldStep_s) {
      const Vec3 between = where(t) - (o.position + o.velocity * t);
      room = std::min(room, std::hypot(between.x(), between.y()) - o.radius - params_.robot_radius - kCourseDoubt * t);
    }
  }
  return room;
}

// Of kEscapeDirections directions at the aside speed (each cut to what
// stops short of the scan's returns that way), and standing still, the
// velocity that keeps the most room from the moving objects.
Vec3 Reflex::escape(const Vec3& position, const Vec3& now) const {
  Vec3 best = Vec3::Zero();
  double best_room = room_over_horizon(position, now, best);
  for (int k = 0; k < kEscapeDirections; ++k) {
    const double a = 2.0 * kPi * k / kEscapeDirections;
    const Vec3 dir(std::cos(a), std::sin(a), 0.0);
    const Vec3 target = dir * std::min(params_.aside_speed,
                                       stoppable_speed(free_distance(position, dir, params_.aside_margin)));
    const double room = room_over_horizon(position, now, target);
    if (room > best_room) {
      best_room = room;
      best = target;
    }
  }
  return best;
}

Reflex::Yield Reflex::yield_to(const Vec3& position, const Vec3& dir, const ReflexPath& path, double speed, double now_speed,
                               double margin) const {
  Yield y;
  if (!params_.yield) return y;
  const double accel = params_.decel;
  auto flown = [&](double t) {  // from now_speed up to speed at the braking rate
    const double t_up = std::max(0.0, (speed - now_speed) / accel);
    return t <= t_up ? now_speed * t + 0.5 * accel * t * t
                     : now_speed * t_up + 0.5 * accel * t_up * t_up + speed * (t - t_up);
  };
  for (int i = 0; i < objects_.count(); ++i) {
    const MovingObject& o = objects_[i];
    if (!o.moving) continue;
    const double apart = params_.robot_radius + o.radius + margin;
    if (!crosses(o, apart, params_.yield_horizon_s, [&](double t) { return point_ahead(position, dir, path, flown(t)); })) continue;
    y.stop = true;
    // Standing in its way too: the vehicle gets out of the way.
    if (crosses(o, apart, params_.yield_horizon_s, [&](double) { return position; })) y.step_aside = true;
  }
  return y;
}

void Reflex::cap_to_scan(const Vec3& position, Vec3& velocity) const {
  const double speed = std::hypot(velocity.x(), velocity.y());
  if (speed < kStill) return;
  const Vec3 dir(velocity.x() / speed, velocity.y() / speed, 0.0);
  velocity = dir * std::min(speed, stoppable_speed(free_distance(position, dir, params_.aside_margin)));
}

double Reflex::stoppable_speed(double free) const {
  // v * reaction + v^2 / (2 decel) = free, solved for v >= 0.
  const double a = params_.decel, tau = params_.reaction_s;
  return free <= 0.0 ? 0.0 : a * (std::sqrt(tau * tau + 2.0 * free / a) - tau);
}

ReflexAction Reflex::limit(const Vec3& position, const Vec3& velocity, const ReflexPath& path, Vec3& setpoint_position,
                           Vec3& setpoint_velocity) {
  if (!params_.enabled || (points_ == 0 && objects_.count() == 0)) {
    yielding_ = false;
    return ReflexAction::kNone;
  }
  const Vec3 commanded(setpoint_velocity.x(), setpoint_velocity.y(), 0.0);
  const double speed = commanded.norm();
  if (speed < kStill) return ReflexAction::kNone;
  const Vec3 dir = commanded / speed;
  // The vehicle may be faster along that direction than commanded (wind, a
  // plan that just slowed down): it is its speed that has to stop.
  const double along = velocity.x() * dir.x() + velocity.y() * dir.y();
  const double moving = std::max(speed, along);
  double allowed = stoppable_speed(has_samples(path) ? free_distance(position, path) : free_distance(position, dir, params_.side_margin));
  // Where the vehicle itself heads (pulled back to its trajectory after a
  // step aside, blown by a gust) it must be able to stop too.
  const double own_speed = std::hypot(velocity.x(), velocity.y());
  if (own_speed > kStill) {
    const Vec3 own_dir(velocity.x() / own_speed, velocity.y() / own_speed, 0.0);
    const double own_allowed = stoppable_speed(free_distance(position, own_dir, params_.side_margin));
    if (own_speed > own_allowed) allowed = std::min(allowed, own_allowed);
  }
  // Once yielding, the vehicle waits for a clearer way than it stopped
  // for: on the edge of the margin it would go and stop by turns.
  const Yield y = yield_to(position, dir, path, speed, std::max(0.0, along),
                           params_.yield_margin + (yielding_ ? kResumeMargin : 0.0));
  yielding_ = y.stop;
  if (moving <= allowed && !y.stop) {
    if (!params_.yield || !keep_off(objects_, position, params_.robot_radius, kKeepOff, setpoint_velocity)) return ReflexAction::kNone;
    cap_to_scan(position, setpoint_velocity);
    return ReflexAction::kYield;
  }
  const double z = setpoint_position.z();
  setpoint_position = Vec3(position.x(), position.y(), z);
  setpoint_velocity = dir * (y.stop ? 0.0 : std::min(speed, allowed));
  if (y.step_aside) setpoint_velocity = escape(position, Vec3(velocity.x(), velocity.y(), 0.0));
  setpoint_velocity.z() = 0.0;
  if (params_.yield) (void)keep_off(objects_, position, params_.robot_radius, kKeepOff, setpoint_velocity);
  cap_to_scan(position, setpoint_velocity);
  return moving > allowed ? ReflexAction::kBrake : ReflexAction::kYield;
}

}  // namespace dqp
