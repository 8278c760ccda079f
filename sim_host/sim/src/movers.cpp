#include <dqp/sim/movers.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <dqp/host/input_error.hpp>
#include <dqp/rng.hpp>

namespace dqp::sim {

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

// The waypoints walked, in order, over one period of the mode: a loop closes
// back to the first, a bounce comes back along the path.
std::vector<Vec2> walked(const Mover& m) {
  std::vector<Vec2> pts = m.path;
  if (m.mode == MoverPathMode::kLoop && pts.size() > 1) pts.push_back(pts.front());
  if (m.mode == MoverPathMode::kBounce)
    for (std::size_t i = pts.size(); i-- > 1;) pts.push_back(pts[i - 1]);
  return pts;
}

double length_of(const std::vector<Vec2>& pts) {
  double len = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) len += (pts[i] - pts[i - 1]).norm();
  return len;
}

// Where `s` metres along the polyline lead, and the direction there.
void along(const std::vector<Vec2>& pts, double s, Vec2& where, Vec2& heading) {
  heading.setZero();
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const Vec2 leg = pts[i] - pts[i - 1];
    const double len = leg.norm();
    if (len <= 0.0) continue;
    heading = leg / len;
    if (s <= len) {
      where = pts[i - 1] + heading * s;
      return;
    }
    s -= len;
  }
  where = pts.back();
}

// The walk's state at time t: position, and the unit direction it moves in
// (zero while it stands).
void state_at(const Mover& m, double t, Vec2& where, Vec2& heading) {
  const std::vector<Vec2> pts = walked(m);
  const double period = length_of(pts);
  double s = m.speed * (std::clamp(t, m.start_s, m.stop_s) - m.start_s);
  const bool moving = period > 0.0 && t >= m.start_s && t < m.stop_s && (m.mode != MoverPathMode::kOnce || s < period);
  if (period > 0.0) s = m.mode == MoverPathMode::kOnce ? std::min(s, period) : std::fmod(s, period);
  along(pts, s, where, heading);
  if (!moving) heading.setZero();
}

}  // namespace

MoverPose Mover::pose_at(double t) const {
  MoverPose pose;
  pose.mover = this;
  Vec2 heading;
  state_at(*this, t, pose.centre, heading);
  pose.velocity = heading * speed;
  return pose;
}

std::vector<Vec2> Mover::track(double step) const {
  const std::vector<Vec2> pts = walked(*this);
  std::vector<Vec2> out{pts.front()};
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const double len = (pts[i] - pts[i - 1]).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int k = 1; k <= n; ++k) out.push_back(pts[i - 1] + (pts[i] - pts[i - 1]) * (static_cast<double>(k) / n));
  }
  return out;
}

double MoverPose::distance(const Vec2& p) const {
  const Vec2 d = p - centre;
  if (mover->shape == MoverShape::kDisc) return d.norm() - mover->radius;
  const Vec2 outside = d.cwiseAbs() - mover->half_size;
  return outside.cwiseMax(0.0).norm() + std::min(outside.maxCoeff(), 0.0);
}

double MoverPose::ray(const Vec2& from, const Vec2& dir) const {
  const Vec2 rel = from - centre;
  if (mover->shape == MoverShape::kDisc) {
    // |rel + s dir| = r with dir of unit length: the smaller root ahead.
    const double r = mover->radius;
    const double b = rel.dot(dir), c = rel.squaredNorm() - r * r;
    if (c <= 0.0) return 0.0;
    const double disc = b * b - c;
    if (disc < 0.0 || b > 0.0) return kNever;
    return -b - std::sqrt(disc);
  }
  // Slabs: where the ray is inside both the x and the y band of the box.
  double enter = 0.0, leave = kNever;
  for (int k = 0; k < 2; ++k) {
    const double half = mover->half_size[k];
    if (dir[k] == 0.0) {
      if (std::fabs(rel[k]) > half) return kNever;
      continue;
    }
    double a = (-half - rel[k]) / dir[k], b = (half - rel[k]) / dir[k];
    if (a > b) std::swap(a, b);
    enter = std::max(enter, a);
    leave = std::min(leave, b);
  }
  return enter <= leave ? enter : kNever;
}

std::vector<MoverPose> poses_at(const std::vector<Mover>& movers, double t) {
  std::vector<MoverPose> poses;
  poses.reserve(movers.size());
  for (const Mover& m : movers) poses.push_back(m.pose_at(t));
  return poses;
}

double movers_ray(const std::vector<MoverPose>& poses, const Vec2& from, double angle, double max_range) {
  const Vec2 dir(std::cos(angle), std::sin(angle));
  double nearest = max_range;
  for (const MoverPose& pose : poses) nearest = std::min(nearest, pose.ray(from, dir));
  return nearest;
}

namespace {

// The mover's reach beyond its centre: its radius, or its box's half diagonal.
double reach(const Mover& m) { return m.shape == MoverShape::kDisc ? m.radius : m.half_size.norm(); }

bool keeps_away(const Mover& m, const Vec2& point, double distance) {
  for (const Vec2& p : m.track(0.1))
    if ((p - point).norm() < distance) return false;
  return true;
}

}  // namespace

bool track_is_clear(const TruthMap& truth, const Mover& mover, double margin) {
  const double need = reach(mover) + margin;
  for (const Vec2& p : mover.track(0.5 * truth.resolution()))
    if (!truth.inside(p.x(), p.y()) || truth.clearance(p.x(), p.y(), need) < need) return false;
  return true;
}

std::vector<Mover> random_movers(const TruthMap& truth, int count, double speed, std::uint64_t seed, const Vec2& start,
                                 const Vec2& goal, double keep_clear) {
  constexpr double kRadius = 0.3;            // a person, or a small aircraft
  constexpr double kShortest = 3.0, kLongest = 10.0;  // m, one leg of the walk
  constexpr int kTriesEach = 2000;
  Rng rng(seed, 0x30e25ULL);
  std::vector<Mover> movers;
  const double x0 = truth.origin_x(), y0 = truth.origin_y();
  for (int n = 0; n < count; ++n) {
    bool placed = false;
    for (int attempt = 0; attempt < kTriesEach && !placed; ++attempt) {
      const Vec2 a(x0 + rng.uniform() * truth.size_x(), y0 + rng.uniform() * truth.size_y());
      const double heading = 2.0 * M_PI * rng.uniform();
      const double len = kShortest + (kLongest - kShortest) * rng.uniform();
      Mover m;
      m.kind = "random";
      m.radius = kRadius;
      m.path = {a, a + len * Vec2(std::cos(heading), std::sin(heading))};
      m.mode = MoverPathMode::kBounce;
      m.speed = speed;
      if (!track_is_clear(truth, m, 0.05) || !keeps_away(m, start, keep_clear) || !keeps_away(m, goal, keep_clear)) continue;
      // Each starts at its own point of the walk, so they do not move in step.
      m.start_s = -rng.uniform() * 2.0 * len / speed;
      movers.push_back(std::move(m));
      placed = true;
    }
    if (!placed) {
      char why[200];
      std::snprintf(why, sizeof why, "--movers: no room for mover %d of %d: no walk of %g m or more clear of the obstacles "
                    "and %g m from start and goal", n + 1, count, kShortest, keep_clear);
      throw host::InputError(why);
    }
  }
  return movers;
}

}  // namespace dqp::sim
