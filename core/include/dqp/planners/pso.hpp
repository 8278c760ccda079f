#pragma once
// Particle swarm optimisation over a few spline control points (the paper's
// baseline, structured as Plannie's): each particle is K control points
// between start and goal; its cost is the length L of the cubic spline through
// start, the points and goal, times (1 + violation_weight * violation), where
// violation is the mean over spline samples of max(0, 1 - clearance / radius).
// The best particle is then checked exactly; if it still collides the plan fails.
#include <dqp/capacity.hpp>
#include <dqp/planners/planner.hpp>
#include <dqp/trajectory/refine.hpp>

namespace dqp {

struct PsoParams {
  int particles = 20;          // Plannie
  int iterations = 30;         // Plannie
  int control_points = 5;      // Plannie
  double personal = 1.5;       // paper: personal coefficient
  double global = 1.5;         // paper: global coefficient
  double inertia = 1.0;        // paper: inertia weight ...
  double damping = 0.98;       // ... multiplied by this every iteration
  double violation_weight = 100.0;  // Plannie: cost L * (1 + 100 * violation)
  int samples = 100;           // spline samples per cost evaluation
  double max_velocity_fraction = 0.1;  // |v| per axis <= 0.1 * map extent (Plannie / yarpiz)
};

class PsoPlanner final : public Planner {
 public:
  static constexpr int kMaxParticles = kMaxPsoParticles;  // the board file's max_pso_particles
  static constexpr int kMaxControlPoints = 16;

  PsoParams& params() { return params_; }
  const char* name() const override { return "pso"; }
  Status find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) override;
  std::size_t static_bytes() const override { return sizeof(*this); }

 private:
  // Cost of the control points `cp`; also the violation, through `violation`.
  double cost(const GridMap& map, const PlanInput& in, const Vec3* cp, double* violation);
  [[nodiscard]] bool fit(const PlanInput& in, const Vec3* cp);
  // Where the control points may be, and how fast they may move.
  struct Bounds {
    Vec3 lo, hi, vmax;
    bool planar;
  };
  // Random particles at rest; returns the best cost among them.
  double seed_swarm(const PlanInput& in, Rng& rng, const Bounds& b, int particles);
  // One velocity and position update of particle p; it bounces off the map's edge.
  void move_particle(int p, const Bounds& b, double inertia, Rng& rng);
  // The best particle's spline, sampled at half a cell into `raw`: kNoPath
  // unless every piece is collision-free against the inflated obstacles.
  [[nodiscard]] Status sample_best(const PlanInput& in, Vector<Vec3>& raw);

  PsoParams params_{};
  int points_ = 5;  // control points of the current plan (params clamped to capacity)
  Vec3 position_[kMaxParticles][kMaxControlPoints]{};
  Vec3 velocity_[kMaxParticles][kMaxControlPoints]{};
  Vec3 personal_best_[kMaxParticles][kMaxControlPoints]{};
  double personal_cost_[kMaxParticles]{};
  Vec3 global_best_[kMaxControlPoints]{};
  Polyline knots_;
  CubicSpline spline_;
};

}  // namespace dqp
