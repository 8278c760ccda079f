#pragma once
// Moving objects seen by the LIDAR: people, vehicles, other aircraft. Each
// scan's returns are cut into segments where neighbouring returns jump
// apart; a segment small enough to be a body (at most kMaxExtent across) is
// an object candidate, its centre estimated behind the visible arc. Objects
// are matched scan to scan by nearest predicted position, their centre and
// velocity filtered (alpha-beta) over the matches. An object is moving once it was matched in
// kMinHits scans at kMinSpeed or more and has gone kMinTravel from where it
// was first seen; static small things (trunks, posts) stay below them.
//
// Allocation-free (kMaxObjects tracked, kMaxSegments per scan); deterministic
// on the scans (their stamps time the velocities). Cost per scan: one pass
// over the beams and segments x objects matches.
#include <cstdint>

#include <dqp/geometry.hpp>
#include <dqp/map/grid_map.hpp>
#include <dqp/map/scan.hpp>

namespace dqp {

struct MovingObject {
  Vec3 position = Vec3::Zero();  // the estimated centre (z: the sensor's)
  Vec3 velocity = Vec3::Zero();
  Vec3 first_seen = Vec3::Zero();  // where the track began
  double radius = 0.0;           // half the visible extent
  double seen_s = 0.0;           // stamp of the last scan that matched it
  int hits = 0;                  // scans matched
  bool entered_free = false;     // once seen in space the map held free
  bool moving = false;
};

class MovingObjects {
 public:
  static constexpr int kMaxObjects = 32;
  static constexpr int kMaxSegments = 96;
  static constexpr double kMaxExtent = 1.5;  // m: larger segments are walls
  static constexpr int kMinHits = 3;
  static constexpr double kMinSpeed = 0.5;   // m/s
  // m from where it was first seen: the estimated centre of a trunk wanders
  // as the vehicle flies round it (its visible arc turns), by less than this.
  static constexpr double kMinTravel = 0.4;
  static constexpr double kMaxSpeed = 6.0;   // m/s: the fastest body matched
  static constexpr double kForget_s = 0.35;  // unseen for this long: dropped
  // Evidence at or below which a cell counts as seen free for a while (two
  // passes of GridMap's model), and the returns of a segment that must fall
  // in such cells for it to have entered free space.
  static constexpr int kFreeEvidence = -8;
  static constexpr int kFreeReturns = 2;
  // Gains of the tracking filter (position, velocity) on a scan's residual.
  static constexpr double kTrackAlpha = 0.5;
  static constexpr double kTrackBeta = 0.2;

  void clear() { count_ = 0; }
  // Matches the scan's small segments to the tracked objects; `map` as it
  // was before the scan (null: no object ever counts as moving).
  void update(const Scan& scan, const GridMap* map);
  int count() const { return count_; }
  const MovingObject& operator[](int i) const { return objects_[i]; }

 private:
  struct Segment {
    Vec3 centre = Vec3::Zero();
    double radius = 0.0;
    bool in_free = false;
  };
  int segment(const Scan& scan, const GridMap* map);  // into segments_
  void match(const Segment& s, double t, bool* taken);

  MovingObject objects_[kMaxObjects];
  Segment segments_[kMaxSegments];  // of the scan being matched
  int count_ = 0;
};

}  // namespace dqp
