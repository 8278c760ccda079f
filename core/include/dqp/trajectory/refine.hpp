#pragma once
// Post-processing shared by every planner (paper Algorithm 2 and Sec. 4.3):
//  1. line-of-sight pruning of the raw path against the inflated map,
//  2. tightening: densify the pruned path and prune again until it stops
//     getting shorter (brings vertices onto obstacle corners),
//  3. a natural cubic spline through the kept nodes, parametrised by chord
//     length and sampled at a fixed arc length with heading and curvature,
//  4. verification: a spline piece that comes closer to an obstacle than the
//     robot radius gets more knots; after the last repair round it falls back
//     to the pruned polyline. The returned trajectory never collides.
#include <dqp/geometry.hpp>
#include <dqp/map/grid_map.hpp>
#include <dqp/status.hpp>
#include <dqp/trajectory/trajectory.hpp>

namespace dqp {

// Natural cubic spline through knots, parametrised by cumulative chord length;
// one cubic per interval, C2 at the interior knots, zero curvature at the ends.
class CubicSpline {
 public:
  // False when there are more knots than the capacity or fewer than two, or
  // two consecutive knots coincide.
  [[nodiscard]] bool fit(const Vector<Vec3>& knots);
  std::size_t intervals() const { return knots_.size() - 1; }
  double interval_length(std::size_t i) const { return s_[i + 1] - s_[i]; }
  // Point at parameter t in [0, interval_length(i)] of interval i, with the
  // first and second derivatives with respect to the parameter.
  Vec3 eval(std::size_t i, double t, Vec3* d1 = nullptr, Vec3* d2 = nullptr) const;

 private:
  Polyline knots_;
  StaticVector<double, kMaxPath> s_;
  StaticVector<Vec3, kMaxPath> m_;      // second derivatives at the knots
  StaticVector<double, kMaxPath> c_;    // Thomas algorithm scratch
  StaticVector<Vec3, kMaxPath> d_;
};

// The paper's refinement is steps 1 and 3; the rest are extras, each of
// which can be switched off (dqp-sim --prune-margin, --extra-knots, --tighten,
// --spline-repair, --spline; docs/q-learning.md "Paper mode").
struct RefineParams {
  double sample_spacing_m = 0.1;  // arc length between trajectory samples
  double prune_margin_m = 0.05;   // extra clearance asked of shortcuts, so the spline has room
  // Knots further apart than this get extra knots on the polyline between
  // them: a natural spline through a few far-apart knots swings wide of the
  // straight legs; with bounded spacing it rounds the corners and follows the
  // legs. 0: no extra knots.
  double max_knot_spacing_m = 2.0;
  int tighten_rounds = 8;         // 0: no tightening
  // Rounds that add knots where the spline strays; 0: a straying piece goes
  // straight to the pruned polyline (the verification itself always runs).
  int spline_repair_rounds = 6;
  bool smooth = true;             // false: the trajectory is the pruned polyline
  // A shortcut must also cost no more than the nodes it skips (length plus
  // risk_weight times the length in the risk zone); false: line of sight alone.
  bool prune_risk_cost = true;
  // Nodes probed past a blocked shortcut before the pruning keeps the last
  // good one; 0: every later node (Algorithm 2's inner loop, O(n^2)).
  int prune_lookahead = 8;

  // The paper's Algorithm 2 and spline: line-of-sight pruning at the robot
  // radius over every later node, a spline through the kept nodes. The
  // verification stays (a piece that strays becomes the pruned polyline):
  // the paper's B-spline (Plannie) keeps inside its control polygon, an
  // interpolating cubic through far-apart knots does not (docs/q-learning.md).
  static RefineParams paper() {
    RefineParams p;
    p.prune_margin_m = 0.0;
    p.max_knot_spacing_m = 0.0;
    p.tighten_rounds = 0;
    p.spline_repair_rounds = 0;
    p.prune_risk_cost = false;
    p.prune_lookahead = 0;
    return p;
  }
};

class PathRefiner {
 public:
  // raw: start..goal, every edge collision-free at the robot radius.
  Status refine(const GridMap& map, const Vector<Vec3>& raw, const RefineParams& params, Vector<Vec3>& pruned,
                Vector<TrajectorySample>& trajectory, RefineReport& report);

  // Single steps, public for tests and for planners that need them.
  // kCapacityExceeded when `in` holds more points than the refiner's scratch
  // (kMaxPath) or than `out` can hold.
  [[nodiscard]] Status prune(const GridMap& map, const Vector<Vec3>& in, const RefineParams& params, Vector<Vec3>& out);
  // The tightening's pruning of a densified path, where in[j]..in[leg_end[j]]
  // lie on one straight leg of a path pruned before: those probes pass
  // unchecked, and on a later leg the last node in sight is found by halving.
  [[nodiscard]] Status prune(const GridMap& map, const Vector<Vec3>& in, const int* leg_end, const RefineParams& params,
                             Vector<Vec3>& out);
  // Cost used by pruning: length plus SafetyParams::risk_weight times the length in the risk zone.
  static double segment_cost(const GridMap& map, const Vec3& a, const Vec3& b);
  // segment_cost(map, a, b) <= bound, the same answer, sampling the risk zone
  // only as far as it must.
  static bool segment_cost_at_most(const GridMap& map, const Vec3& a, const Vec3& b, double bound);

 private:
  // Steps 1 and 2: prune, then densify and prune again while the cost falls.
  [[nodiscard]] Status prune_and_tighten(const GridMap& map, const Vector<Vec3>& raw, const RefineParams& params, Vector<Vec3>& pruned,
                         double raw_length_m);
  // The spline's knots: the pruned nodes, at most max_knot_spacing_m apart.
  [[nodiscard]] Status place_knots(const Vector<Vec3>& pruned, const RefineParams& params);
  // Steps 3 and 4: the spline through knots_, sampled and checked; pieces that
  // stray get more knots, then become straight. kNoPath when straight pieces
  // collide too.
  [[nodiscard]] Status fit_checked_spline(const GridMap& map, const RefineParams& params, double pruned_length_m,
                                          Vector<TrajectorySample>& trajectory);
  // Marks the knot intervals whose samples come closer than the robot radius
  // (interval_bad_); true when any does.
  bool mark_straying_intervals(const GridMap& map, const Vector<TrajectorySample>& trajectory);
  // More knots where the spline strays: the midpoints of the offending
  // intervals, which lie on the collision-free pruned polyline.
  [[nodiscard]] Status add_repair_knots();
  // Points at most `spacing` apart along `in`; is_vertex_ marks the points of `in`.
  [[nodiscard]] bool densify(const Vector<Vec3>& in, double spacing, Vector<Vec3>& out);
  // A greedy prune keeps a vertex on an obstacle's corner wherever its anchor
  // sees no further; tightening moves it only if the corner is cut: each
  // vertex of `in` becomes two points on its legs (at most halfway along
  // each) where the segment between them is clear and costs no more than the
  // corner, the longest such cut of the ones halving from there. False when
  // `out` is full.
  [[nodiscard]] bool cut_corners(const GridMap& map, const RefineParams& params, const Vector<Vec3>& in,
                                 Vector<Vec3>& out) const;
  // leg_end_ of the n points densify wrote (after their reversal when `reversed`).
  void find_leg_ends(std::size_t n, bool reversed);
  [[nodiscard]] bool sample(const GridMap& map, const Vector<Vec3>& knots, const bool* straight, double spacing, Vector<TrajectorySample>& out,
              StaticVector<int, kMaxPath>& interval_of_sample) const;

  Polyline scratch_a_;
  Polyline scratch_b_;
  Polyline knots_;
  StaticVector<double, kMaxPath> cost_prefix_;
  CubicSpline spline_;
  StaticVector<int, kMaxPath> sample_interval_;
  bool straight_[kMaxPath]{};
  bool interval_bad_[kMaxPath]{};
  bool is_vertex_[kMaxPath]{};
  int leg_end_[kMaxPath]{};
};

}  // namespace dqp
