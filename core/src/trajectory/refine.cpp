#include <dqp/trajectory/refine.hpp>

#include <algorithm>
#include <cmath>

namespace dqp {

namespace {

constexpr double kCostEpsilon = 1e-9;

double polyline_cost(const GridMap& map, const Vector<Vec3>& p) {
  double c = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) c += PathRefiner::segment_cost(map, p[i - 1], p[i]);
  return c;
}

// What a shortcut (pruned edge or cut corner) keeps from every obstacle.
double shortcut_radius(const GridMap& map, const RefineParams& params) {
  return map.safety().robot_radius + params.prune_margin_m;
}

// Whether a straight shortcut from a to b may replace a route: it keeps
// shortcut_radius from every obstacle and, with prune_risk_cost, costs no
// more than the route (`route_cost()`, asked only when the segment is clear).
// The one rule for pruned edges and cut corners alike.
template <class RouteCost>
bool shortcut_allowed(const GridMap& map, const RefineParams& params, const Vec3& a, const Vec3& b,
                      RouteCost&& route_cost) {
  if (!map.segment_clear(a, b, shortcut_radius(map, params))) return false;
  return !params.prune_risk_cost || PathRefiner::segment_cost_at_most(map, a, b, route_cost());
}

}  // namespace

double PathRefiner::segment_cost(const GridMap& map, const Vec3& a, const Vec3& b) {
  const double len = (b - a).norm();
  const double w = map.safety().risk_weight;
  if (w <= 0.0) return len;
  return len + w * map.segment_risk_length(a, b);
}

bool PathRefiner::segment_cost_at_most(const GridMap& map, const Vec3& a, const Vec3& b, double bound) {
  const double len = (b - a).norm();
  const double w = map.safety().risk_weight;
  if (w <= 0.0) return len <= bound;
  if (len > bound) return false;  // the risk only adds
  // Most rejected shortcuts are rejected by their risk: stop counting it once
  // it alone is over what is left. The cost only grows with the risk, so a
  // count stopped there answers as the whole count would, unless rounding
  // leaves the stopped cost at the bound; then the whole count decides.
  const double enough = (bound - len) / w;
  double risk = map.segment_risk_length(a, b, enough);
  if (risk > enough && len + w * risk <= bound) risk = map.segment_risk_length(a, b);
  return len + w * risk <= bound;
}

Status PathRefiner::prune(const GridMap& map, const Vector<Vec3>& in, const RefineParams& params, Vector<Vec3>& out) {
  return prune(map, in, nullptr, params, out);
}

Status PathRefiner::prune(const GridMap& map, const Vector<Vec3>& in, const int* leg_end, const RefineParams& params,
                          Vector<Vec3>& out) {
  out.clear();
  const std::size_t n = in.size();
  if (n <= 2) return out.assign(in) ? Status::kOk : Status::kCapacityExceeded;
  // cost_prefix_ and out take at most n entries: with n within both
  // capacities the push_backs below cannot fail.
  if (n > cost_prefix_.capacity() || n > out.capacity()) return Status::kCapacityExceeded;
  cost_prefix_.clear();
  (void)cost_prefix_.push_back(0.0);
  for (std::size_t k = 1; k < n; ++k)
    (void)cost_prefix_.push_back(cost_prefix_[k - 1] + segment_cost(map, in[k - 1], in[k]));

  auto shortcut_ok = [&](std::size_t from, std::size_t to) {
    return shortcut_allowed(map, params, in[from], in[to],
                            [&] { return cost_prefix_[to] - cost_prefix_[from] + kCostEpsilon; });
  };

  // Algorithm 2's inner loop: every later node until `lookahead` blocked in a row.
  const std::size_t lookahead = params.prune_lookahead > 0 ? static_cast<std::size_t>(params.prune_lookahead) : n;
  auto furthest_probed_node = [&](std::size_t anchor) {
    std::size_t keep = anchor + 1;
    for (std::size_t probe = keep + 1, misses = 0; probe < n && misses <= lookahead; ++probe) {
      if (shortcut_ok(anchor, probe)) {
        keep = probe;
        misses = 0;
      } else {
        ++misses;
      }
    }
    return keep;
  };
  // Along a densified path, leg by leg: the rest of the anchor's own leg is a
  // piece of a segment checked before, so every probe along it would pass; a
  // later leg whose end is in sight is taken whole, else its last node in
  // sight is found by halving (the nodes in sight along one straight leg
  // are, but for rare shapes, the ones up to a point; a shortcut taken is
  // always one checked).
  auto furthest_node_by_legs = [&](std::size_t anchor) {
    std::size_t keep = std::max(anchor + 1, static_cast<std::size_t>(leg_end[anchor]));
    while (keep + 1 < n) {
      const std::size_t leg_last = static_cast<std::size_t>(leg_end[keep]);
      if (shortcut_ok(anchor, leg_last)) {
        keep = leg_last;
        continue;
      }
      for (std::size_t blocked = leg_last; blocked - keep > 1;) {
        const std::size_t mid = keep + (blocked - keep) / 2;
        (shortcut_ok(anchor, mid) ? keep : blocked) = mid;
      }
      break;
    }
    return keep;
  };

  (void)out.push_back(in[0]);
  for (std::size_t anchor = 0; anchor + 1 < n;) {
    anchor = leg_end ? furthest_node_by_legs(anchor) : furthest_probed_node(anchor);
    (void)out.push_back(in[anchor]);
  }
  return Status::kOk;
}

bool PathRefiner::densify(const Vector<Vec3>& in, double spacing, Vector<Vec3>& out) {
  out.clear();
  if (in.empty()) return true;
  (void)out.push_back(in[0]);  // out is empty
  is_vertex_[0] = true;
  for (std::size_t i = 1; i < in.size(); ++i) {
    const Vec3 d = in[i] - in[i - 1];
    const int steps = std::max(1, static_cast<int>(std::ceil(d.norm() / spacing)));
    for (int k = 1; k <= steps; ++k) {
      if (!out.push_back(in[i - 1] + d * (static_cast<double>(k) / steps))) return false;
      is_vertex_[out.size() - 1] = k == steps;
    }
  }
  return true;
}

void PathRefiner::find_leg_ends(std::size_t n, bool reversed) {
  if (reversed) std::reverse(is_vertex_, is_vertex_ + n);
  int next_vertex = static_cast<int>(n) - 1;
  for (std::size_t j = n; j-- > 0;) {
    leg_end_[j] = next_vertex;
    if (is_vertex_[j]) next_vertex = static_cast<int>(j);
  }
}

bool CubicSpline::fit(const Vector<Vec3>& knots) {
  const std::size_t n = knots.size();
  if (n < 2 || n > knots_.capacity()) return false;
  knots_.clear();
  s_.clear();
  // Every array here holds kMaxPath, at least n: none can overflow.
  for (std::size_t i = 0; i < n; ++i) {
    (void)knots_.push_back(knots[i]);
    (void)s_.push_back(i == 0 ? 0.0 : s_[i - 1] + (knots[i] - knots[i - 1]).norm());
    if (i > 0 && !(s_[i] > s_[i - 1])) return false;
  }
  (void)m_.resize(n);
  (void)c_.resize(n);
  (void)d_.resize(n);
  for (std::size_t i = 0; i < n; ++i) m_[i] = Vec3::Zero();
  if (n < 3) return true;
  // Interior rows i = 1..n-2 of  h0 M[i-1] + 2 (h0 + h1) M[i] + h1 M[i+1] = rhs,
  // with M[0] = M[n-1] = 0 (natural ends), solved by the Thomas algorithm.
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double h0 = s_[i] - s_[i - 1];
    const double h1 = s_[i + 1] - s_[i];
    const Vec3 rhs = 6.0 * ((knots_[i + 1] - knots_[i]) / h1 - (knots_[i] - knots_[i - 1]) / h0);
    const double sub = i == 1 ? 0.0 : h0;
    const double denom = 2.0 * (h0 + h1) - sub * (i == 1 ? 0.0 : c_[i - 1]);
    c_[i] = h1 / denom;
    d_[i] = (rhs - sub * (i == 1 ? Vec3::Zero() : d_[i - 1])) / denom;
  }
  for (std::size_t i = n - 2; i >= 1; --i) {
    m_[i] = d_[i] - c_[i] * m_[i + 1];
    if (i == 1) break;
  }
  return true;
}

Vec3 CubicSpline::eval(std::size_t i, double t, Vec3* d1, Vec3* d2) const {
  const double h = s_[i + 1] - s_[i];
  const Vec3& m0 = m_[i];
  const Vec3& m1 = m_[i + 1];
  const double u = h - t;
  const Vec3 a = knots_[i] / h - m0 * (h / 6.0);
  const Vec3 b = knots_[i + 1] / h - m1 * (h / 6.0);
  if (d1) *d1 = -m0 * (u * u / (2.0 * h)) + m1 * (t * t / (2.0 * h)) - a + b;
  if (d2) *d2 = m0 * (u / h) + m1 * (t / h);
  return m0 * (u * u * u / (6.0 * h)) + m1 * (t * t * t / (6.0 * h)) + a * u + b * t;
}

bool PathRefiner::sample(const GridMap& map, const Vector<Vec3>& knots, const bool* straight, double spacing,
                         Vector<TrajectorySample>& out, StaticVector<int, kMaxPath>& interval_of_sample) const {
  out.clear();
  interval_of_sample.clear();
  auto emit = [&](const Vec3& p, const Vec3& d1, const Vec3& d2, double s, int interval) {
    TrajectorySample smp;
    smp.position = p;
    smp.s = s;
    smp.heading = std::atan2(d1.y(), d1.x());
    const double speed = d1.norm();
    smp.curvature = speed > 1e-12 ? d1.cross(d2).norm() / (speed * speed * speed) : 0.0;
    CellCoord c;
    smp.known = !map.world_to_cell(p, c) || map.state(map.index(c)) != CellState::kUnknown;
    return out.push_back(smp) && interval_of_sample.push_back(interval);
  };
  double arc = 0.0;
  double next_target = spacing;
  {
    Vec3 d1, d2;
    if (straight[0]) {
      d1 = knots[1] - knots[0];
      d2 = Vec3::Zero();
    } else {
      spline_.eval(0, 0.0, &d1, &d2);
    }
    if (!emit(knots[0], d1, d2, 0.0, 0)) return false;
  }
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
    const double h = spline_.interval_length(i);
    const int sub = std::max(4, static_cast<int>(std::ceil(4.0 * h / spacing)));
    Vec3 prev = knots[i];
    for (int k = 1; k <= sub; ++k) {
      const double t = h * k / sub;
      Vec3 d1, d2;
      Vec3 p;
      // Most sub-steps emit no sample: a spline's derivatives are evaluated
      // only for one that does.
      bool have_derivatives = straight[i];
      if (straight[i]) {
        p = knots[i] + (knots[i + 1] - knots[i]) * (static_cast<double>(k) / sub);
        d1 = knots[i + 1] - knots[i];
        d2 = Vec3::Zero();
      } else {
        p = spline_.eval(i, t);
      }
      const double step = (p - prev).norm();
      while (arc + step >= next_target && step > 0.0) {
        if (!have_derivatives) {
          (void)spline_.eval(i, t, &d1, &d2);
          have_derivatives = true;
        }
        const double f = (next_target - arc) / step;
        const Vec3 q = prev + (p - prev) * f;
        if (!emit(q, d1, d2, next_target, static_cast<int>(i))) return false;
        next_target += spacing;
      }
      arc += step;
      prev = p;
    }
  }
  // The goal itself closes the trajectory (replacing a sample that fell on top of it).
  if (out.size() > 1 && arc - out.back().s < 0.25 * spacing) {
    out.pop_back();
    interval_of_sample.pop_back();
  }
  Vec3 d1 = knots.back() - knots[knots.size() - 2];
  return emit(knots.back(), d1, Vec3::Zero(), arc, static_cast<int>(knots.size()) - 2);
}

Status PathRefiner::prune_and_tighten(const GridMap& map, const Vector<Vec3>& raw, const RefineParams& params,
                                      Vector<Vec3>& pruned, double raw_length_m) {
  // Passes alternate direction: a forward pass leaves a vertex past an
  // obstacle corner (the furthest point the anchor sees), the backward pass
  // then pulls it back onto the corner.
  if (const Status st = prune(map, raw, params, pruned); st != Status::kOk) return st;
  double best_cost = polyline_cost(map, pruned);
  const double dense_spacing = std::max(0.5 * map.resolution(), raw_length_m / (0.5 * scratch_a_.capacity()));
  int idle_rounds = 0;
  for (int round = 0; round < params.tighten_rounds && idle_rounds < 2; ++round) {
    const bool backward = round % 2 == 0;
    if (!densify(pruned, dense_spacing, scratch_a_)) break;
    if (backward) reverse(scratch_a_);
    find_leg_ends(scratch_a_.size(), backward);
    (void)prune(map, scratch_a_, leg_end_, params, scratch_b_);  // both hold kMaxPath: it fits
    if (backward) reverse(scratch_b_);
    if (!cut_corners(map, params, scratch_b_, scratch_a_)) break;
    const double cost = polyline_cost(map, scratch_a_);
    if (cost >= best_cost - 1e-4) {
      ++idle_rounds;
      continue;
    }
    idle_rounds = 0;
    best_cost = cost;
    if (!pruned.assign(scratch_a_)) return Status::kCapacityExceeded;
  }
  return Status::kOk;
}

bool PathRefiner::cut_corners(const GridMap& map, const RefineParams& params, const Vector<Vec3>& in,
                              Vector<Vec3>& out) const {
  out.clear();
  if (in.empty()) return true;
  (void)out.push_back(in[0]);  // out is empty
  const double shortest_cut = 0.25 * map.resolution();
  for (std::size_t i = 1; i + 1 < in.size(); ++i) {
    const Vec3 &before = in[i - 1], &corner = in[i], &after = in[i + 1];
    const double leg_in = (corner - before).norm(), leg_out = (after - corner).norm();
    // At most half of either leg: the cuts of two neighbouring corners never cross.
    bool cut = false;
    for (double d = 0.5 * std::min(leg_in, leg_out); d >= shortest_cut && !cut; d *= 0.5) {
      const Vec3 p = corner + (before - corner) * (d / leg_in);
      const Vec3 q = corner + (after - corner) * (d / leg_out);
      cut = shortcut_allowed(map, params, p, q,
                             [&] { return segment_cost(map, p, corner) + segment_cost(map, corner, q); });
      if (cut && !(out.push_back(p) && out.push_back(q))) return false;
    }
    if (!cut && !out.push_back(corner)) return false;
  }
  return out.push_back(in.back());
}

Status PathRefiner::place_knots(const Vector<Vec3>& pruned, const RefineParams& params) {
  knots_.clear();
  for (std::size_t i = 0; i < pruned.size(); ++i) {
    const Vec3& p = pruned[i];
    if (!knots_.empty() && (p - knots_.back()).norm() <= 1e-9) continue;
    if (!knots_.empty() && params.max_knot_spacing_m > 0.0) {
      const Vec3 from = knots_.back();
      const int pieces = static_cast<int>(std::ceil((p - from).norm() / params.max_knot_spacing_m));
      for (int k = 1; k < pieces; ++k)
        if (!knots_.push_back(from + (p - from) * (static_cast<double>(k) / pieces))) return Status::kCapacityExceeded;
    }
    if (!knots_.push_back(p)) return Status::kCapacityExceeded;
  }
  return Status::kOk;
}

bool PathRefiner::mark_straying_intervals(const GridMap& map, const Vector<TrajectorySample>& trajectory) {
  const double radius = map.safety().robot_radius;
  std::fill(interval_bad_, interval_bad_ + knots_.size(), false);
  bool any_bad = false;
  for (std::size_t k = 1; k < trajectory.size(); ++k) {
    if (map.segment_clear(trajectory[k - 1].position, trajectory[k].position, radius)) continue;
    interval_bad_[sample_interval_[k - 1]] = true;
    interval_bad_[sample_interval_[k]] = true;
    any_bad = true;
  }
  return any_bad;
}

Status PathRefiner::add_repair_knots() {
  scratch_a_.clear();
  for (std::size_t i = 0; i + 1 < knots_.size(); ++i) {
    if (!scratch_a_.push_back(knots_[i])) return Status::kCapacityExceeded;
    if (interval_bad_[i] && !scratch_a_.push_back(0.5 * (knots_[i] + knots_[i + 1]))) return Status::kCapacityExceeded;
  }
  if (!scratch_a_.push_back(knots_.back())) return Status::kCapacityExceeded;
  knots_.assign(scratch_a_);
  return Status::kOk;
}

Status PathRefiner::fit_checked_spline(const GridMap& map, const RefineParams& params, double pruned_length_m,
                                       Vector<TrajectorySample>& trajectory) {
  const double spacing = std::max(params.sample_spacing_m, pruned_length_m * 1.5 / (trajectory.capacity() - 4.0));
  for (std::size_t i = 0; i < kMaxPath; ++i) straight_[i] = !params.smooth;
  for (int round = 0;; ++round) {
    if (!spline_.fit(knots_)) return Status::kCapacityExceeded;
    if (!sample(map, knots_, straight_, spacing, trajectory, sample_interval_)) return Status::kCapacityExceeded;
    if (!mark_straying_intervals(map, trajectory)) return Status::kOk;
    const bool any_straight = std::any_of(straight_, straight_ + knots_.size() - 1, [](bool s) { return s; });
    if (round < params.spline_repair_rounds && !any_straight) {
      if (const Status st = add_repair_knots(); st != Status::kOk) return st;
      continue;
    }
    // Last resort, piece by piece: the pruned polyline itself.
    bool changed = false;
    for (std::size_t i = 0; i + 1 < knots_.size(); ++i) {
      if (interval_bad_[i] && !straight_[i]) {
        straight_[i] = true;
        changed = true;
      }
    }
    if (!changed) return Status::kNoPath;  // straight pieces collide: the raw path was not collision-free
  }
}

Status PathRefiner::refine(const GridMap& map, const Vector<Vec3>& raw, const RefineParams& params, Vector<Vec3>& pruned,
                           Vector<TrajectorySample>& trajectory, RefineReport& report) {
  if (raw.size() < 2 || !(params.sample_spacing_m > 0.0)) return Status::kInvalidArgument;
  report.raw_length_m = polyline_length(raw);
  if (const Status st = prune_and_tighten(map, raw, params, pruned, report.raw_length_m); st != Status::kOk) return st;
  report.pruned_length_m = polyline_length(pruned);
  if (const Status st = place_knots(pruned, params); st != Status::kOk) return st;
  if (knots_.size() < 2) {  // start == goal: a single sample
    trajectory.clear();
    TrajectorySample only;
    only.position = knots_[0];
    (void)trajectory.push_back(only);  // trajectory is empty
    report.path_length_m = 0.0;
    return Status::kOk;
  }
  if (const Status st = fit_checked_spline(map, params, report.pruned_length_m, trajectory); st != Status::kOk) return st;
  if (params.smooth)  // without smoothing every piece is straight by request, not as a fallback
    for (std::size_t i = 0; i + 1 < knots_.size(); ++i) report.spline_fallback_segments += straight_[i] ? 1 : 0;
  report.path_length_m = trajectory.back().s;
  report.unknown_length_m = 0.0;
  for (std::size_t k = 1; k < trajectory.size(); ++k) {
    if (!trajectory[k].known) report.unknown_length_m += trajectory[k].s - trajectory[k - 1].s;
  }
  return Status::kOk;
}

}  // namespace dqp
