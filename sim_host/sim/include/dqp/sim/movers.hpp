#pragma once
// Moving obstacles of a simulated world: people, vehicles, other aircraft.
// Each is a disc or an axis-aligned box that follows a path of waypoints at a
// constant speed; where it is is a function of simulated time alone, so a
// flight with movers is as repeatable as one without. They exist on the
// vehicle's side only: the LIDAR sees them, the collision check counts
// contacts with them; the planner knows them from scans.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <dqp/sim/truth_map.hpp>

namespace dqp::sim {

using Vec2 = Eigen::Vector2d;

enum class MoverShape : std::uint8_t { kDisc, kBox };
// loop: back to the first waypoint and round again; bounce: back along the
// path and forth again; once: to the last waypoint, and stands there.
enum class MoverPathMode : std::uint8_t { kLoop, kBounce, kOnce };

struct Mover;

// Where a mover is at one instant, and what it takes to test against it.
struct MoverPose {
  const Mover* mover = nullptr;
  Vec2 centre = Vec2::Zero();
  Vec2 velocity = Vec2::Zero();  // zero while it stands
  // Distance from `p` to the outline (negative inside).
  double distance(const Vec2& p) const;
  // Distance along the ray from `from` in unit direction `dir` to the
  // outline; +infinity when the ray misses it, 0 from inside.
  double ray(const Vec2& from, const Vec2& dir) const;
};

struct Mover {
  std::string kind = "mover";  // what the report calls it: "walker", "drone"...
  MoverShape shape = MoverShape::kDisc;
  double radius = 0.3;         // disc, m
  Vec2 half_size{0.3, 0.3};    // box: half its width (x) and depth (y), m
  std::vector<Vec2> path;      // at least one waypoint; it starts on the first
  MoverPathMode mode = MoverPathMode::kLoop;
  double speed = 1.0;          // m/s along the path
  double start_s = 0.0;        // stands on the first waypoint until then
  double stop_s = 1e18;        // stands wherever it is from then on

  MoverPose pose_at(double t) const;
  // Every point of its track within one period of its walk, `step` metres apart.
  std::vector<Vec2> track(double step) const;
};

// Every mover's pose at time t.
std::vector<MoverPose> poses_at(const std::vector<Mover>& movers, double t);

// Whether the mover's whole track keeps `margin` metres beyond its outline
// from the truth's obstacles and the map's edge.
bool track_is_clear(const TruthMap& truth, const Mover& mover, double margin);

// N movers for any world, placed by `seed`: discs walking back and forth
// between two points of the truth's free space, their whole track clear of
// its obstacles by their radius and kept `keep_clear` metres from `start`
// and `goal` (a person does not stand on the landing pad). Throws InputError
// when the world has no room for them.
std::vector<Mover> random_movers(const TruthMap& truth, int count, double speed, std::uint64_t seed, const Vec2& start,
                                 const Vec2& goal, double keep_clear);

// The distance a ray travels before it meets any of the posed movers (capped at max_range).
double movers_ray(const std::vector<MoverPose>& poses, const Vec2& from, double angle, double max_range);

}  // namespace dqp::sim
