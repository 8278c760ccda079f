#include <dqp/node/moving_objects.hpp>

#include <algorithm>
#include <cmath>

namespace dqp {

namespace {

// Neighbouring returns further apart than this start a new segment: a few
// beam spacings at their range, and never less than a body's gap.
double jump_at(double range, double increment) { return std::max(0.3, 3.0 * range * std::fabs(increment)); }

struct Open {
  Vec3 first = Vec3::Zero(), last = Vec3::Zero(), sum = Vec3::Zero();
  int points = 0;
  int in_free = 0;  // returns in cells the map held free
};

bool held_free(const GridMap* map, const Vec3& p) {
  CellCoord c;
  if (map == nullptr || !map->world_to_cell(p, c)) return false;
  const int i = map->index(c);
  return map->state(i) == CellState::kFree && map->evidence(i) <= MovingObjects::kFreeEvidence;
}

}  // namespace

int MovingObjects::segment(const Scan& scan, const GridMap* map) {
  int n = 0;
  Open open;
  auto close = [&] {
    const double extent = (open.last - open.first).norm();
    if (open.points >= 2 && extent <= kMaxExtent && n < kMaxSegments) {
      const Vec3 centroid = open.sum / open.points;
      Vec3 away = centroid - scan.origin;
      away.z() = 0.0;
      // The visible arc lies on the near side: the centre is further away.
      const double r = 0.5 * extent;
      segments_[n].centre = away.norm() > 0.0 ? Vec3(centroid + away.normalized() * (0.5 * r)) : centroid;
      segments_[n].radius = r;
      segments_[n].in_free = open.in_free >= kFreeReturns;
      ++n;
    }
    open = Open{};
  };
  const int beams = std::clamp(scan.beams, 0, Scan::kMaxBeams);
  for (int i = 0; i < beams; ++i) {
    const double r = scan.ranges[i];
    if (!(r > 0.0) || r >= scan.range_max) {
      close();
      continue;
    }
    const double a = scan.yaw + scan.angle_min + i * scan.angle_increment;
    const Vec3 p(scan.origin.x() + r * std::cos(a), scan.origin.y() + r * std::sin(a), scan.origin.z());
    if (open.points > 0 && (p - open.last).norm() > jump_at(r, scan.angle_increment)) close();
    if (open.points == 0) open.first = p;
    open.last = p;
    open.sum += p;
    ++open.points;
    open.in_free += held_free(map, p);
  }
  close();
  return n;
}

void MovingObjects::match(const Segment& s, double t, bool* taken) {
  int best = -1;
  double best_d = 0.0;
  for (int k = 0; k < count_; ++k) {
    if (taken[k]) continue;
    const double dt = t - objects_[k].seen_s;
    const Vec3 predicted = objects_[k].position + objects_[k].velocity * dt;
    const double d = (s.centre - predicted).norm();
    if (d <= 0.3 + kMaxSpeed * dt && (best < 0 || d < best_d)) {
      best = k;
      best_d = d;
    }
  }
  if (best < 0) {
    if (count_ == kMaxObjects) return;
    best = count_++;
    objects_[best] = MovingObject{s.centre, Vec3::Zero(), s.centre, s.radius, t, 1, s.in_free, false};
    taken[best] = true;
    return;
  }
  MovingObject& o = objects_[best];
  taken[best] = true;
  const double dt = t - o.seen_s;
  if (dt > 1e-6 && o.hits == 1) {
    o.velocity = (s.centre - o.position) / dt;
    o.position = s.centre;
  } else if (dt > 1e-6) {
    // An alpha-beta filter: the centre of a visible arc jumps by a good part
    // of the body's size from scan to scan, and a velocity from two centres
    // alone would swing by metres a second.
    const Vec3 predicted = o.position + o.velocity * dt;
    const Vec3 residual = s.centre - predicted;
    o.position = predicted + kTrackAlpha * residual;
    o.velocity += (kTrackBeta / dt) * residual;
  }
  o.radius = std::max(o.radius, s.radius);
  o.seen_s = t;
  ++o.hits;
  o.entered_free = o.entered_free || s.in_free;
  o.moving = o.entered_free && o.hits >= kMinHits && o.velocity.head<2>().norm() >= kMinSpeed &&
             (o.position - o.first_seen).head<2>().norm() >= kMinTravel;
}

void MovingObjects::update(const Scan& scan, const GridMap* map) {
  const int n = segment(scan, map);
  const double t = scan.stamp_s;
  // Forget what was not seen lately.
  int kept = 0;
  for (int k = 0; k < count_; ++k)
    if (t - objects_[k].seen_s <= kForget_s && t >= objects_[k].seen_s) objects_[kept++] = objects_[k];
  count_ = kept;
  bool taken[kMaxObjects] = {};
  for (int i = 0; i < n; ++i) match(segments_[i], t, taken);
}

}  // namespace dqp
