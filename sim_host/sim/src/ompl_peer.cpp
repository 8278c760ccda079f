#include <dqp/sim/ompl_peer.hpp>

#include <cmath>
#include <charconv>
#include <memory>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include <dqp/host/input_error.hpp>

namespace dqp::sim {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

struct NamedAlgorithm {
  const char* name;
  OmplAlgorithm algorithm;
};
constexpr NamedAlgorithm kAlgorithms[] = {{"ompl-rrtstar", OmplAlgorithm::kRrtStar},
                                          {"ompl-rrtconnect", OmplAlgorithm::kRrtConnect},
                                          {"ompl-informed-rrtstar", OmplAlgorithm::kInformedRrtStar},
                                          {"ompl-bitstar", OmplAlgorithm::kBitStar}};
constexpr double kMaxTimeLimitMs = 60000.0;
// The RRT family's steering distance: the paper's RRT expansion (RrtParams),
// so OMPL's trees grow in the same steps as the dqp baseline's.
constexpr double kRangeM = 5.0;

// A point of the planning space in the map's frame (2D maps plan at z).
Vec3 to_point(const ob::State* s, int dim, double z) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  return {v[0], v[1], dim == 3 ? v[2] : z};
}

// Uniform samples from the plan's own generator (seeded by plan_path from the
// run's seed), not OMPL's process-wide one: a planner that stops at its first
// solution (RRTConnect) then plans the same path for the same seed. The
// anytime planners still depend on how many samples fit in their time limit,
// and their informed samplers and goal bias draw from OMPL's generator.
class SeededSampler final : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, Rng& rng) : ob::StateSampler(space), rng_(rng) {}
  void sampleUniform(ob::State* s) override {
    const auto& b = space_->as<ob::RealVectorStateSpace>()->getBounds();
    double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t d = 0; d < b.low.size(); ++d) v[d] = rng_.uniform(b.low[d], b.high[d]);
  }
  void sampleUniformNear(ob::State* s, const ob::State* near, double distance) override {
    const double* c = near->as<ob::RealVectorStateSpace::StateType>()->values;
    double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t d = 0; d < space_->getDimension(); ++d) v[d] = rng_.uniform(c[d] - distance, c[d] + distance);
    space_->enforceBounds(s);
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double sd) override {
    const double* c = mean->as<ob::RealVectorStateSpace::StateType>()->values;
    double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t d = 0; d < space_->getDimension(); ++d) {
      // Box-Muller; 1 - u keeps the logarithm's argument in (0, 1].
      const double u = 1.0 - rng_.uniform(), w = rng_.uniform();
      v[d] = c[d] + sd * std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * w);
    }
    space_->enforceBounds(s);
  }

 private:
  Rng& rng_;
};

// Motions checked exactly against the obstacle sub-cells, as the dqp planners
// check theirs (OMPL's default samples the segment at a resolution).
class SegmentValidator final : public ob::MotionValidator {
 public:
  SegmentValidator(const ob::SpaceInformationPtr& si, const GridMap& map, double radius, int dim, double z)
      : ob::MotionValidator(si), map_(map), radius_(radius), dim_(dim), z_(z) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const bool ok = map_.segment_clear(to_point(a, dim_, z_), to_point(b, dim_, z_), radius_);
    (ok ? valid_ : invalid_)++;
    return ok;
  }
  // The last valid point by bisection along the segment (to a thousandth of it).
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>& last_valid) const override {
    if (checkMotion(a, b)) return true;
    const Vec3 pa = to_point(a, dim_, z_), pb = to_point(b, dim_, z_);
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 10; ++i) {
      const double mid = 0.5 * (lo + hi);
      (map_.segment_clear(pa, pa + (pb - pa) * mid, radius_) ? lo : hi) = mid;
    }
    if (last_valid.first != nullptr) si_->getStateSpace()->interpolate(a, b, lo, last_valid.first);
    last_valid.second = lo;
    return false;
  }

 private:
  const GridMap& map_;
  double radius_;
  int dim_;
  double z_;
};

ob::PlannerPtr make_planner(OmplAlgorithm algorithm, const ob::SpaceInformationPtr& si) {
  switch (algorithm) {
    case OmplAlgorithm::kRrtStar: {
      auto p = std::make_shared<og::RRTstar>(si);
      p->setRange(kRangeM);
      return p;
    }
    case OmplAlgorithm::kRrtConnect: {
      auto p = std::make_shared<og::RRTConnect>(si);
      p->setRange(kRangeM);
      return p;
    }
    case OmplAlgorithm::kInformedRrtStar: {
      auto p = std::make_shared<og::InformedRRTstar>(si);
      p->setRange(kRangeM);
      return p;
    }
    case OmplAlgorithm::kBitStar:
      return std::make_shared<og::BITstar>(si);
  }
  return nullptr;
}

class OmplPlanner final : public Planner {
 public:
  explicit OmplPlanner(const OmplSpec& spec);
  const char* name() const override { return name_.c_str(); }
  Status find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) override;
  std::size_t static_bytes() const override { return sizeof(*this); }

 private:
  OmplSpec spec_;
  std::string name_;
};

}  // namespace

bool have_ompl() { return true; }

std::shared_ptr<Planner> make_ompl_planner(const OmplSpec& spec) { return std::make_shared<OmplPlanner>(spec); }

const char* ompl_planner_names() {
  return "ompl-rrtstar[:MS], ompl-rrtconnect[:MS], ompl-informed-rrtstar[:MS], ompl-bitstar[:MS] (MS: time limit per "
         "plan, default 50)";
}

bool parse_ompl_planner(const std::string& name, OmplSpec& out) {
  if (name.rfind("ompl-", 0) != 0) return false;
  const std::string base = name.substr(0, name.find(':'));
  const NamedAlgorithm* found = nullptr;
  for (const NamedAlgorithm& a : kAlgorithms)
    if (base == a.name) found = &a;
  if (found == nullptr)
    throw host::InputError("--planner '" + name.substr(0, 40) + "': unknown OMPL planner; valid: " + ompl_planner_names());
  OmplSpec spec;
  spec.algorithm = found->algorithm;
  if (base.size() < name.size()) {
    const char* text = name.c_str() + base.size() + 1;
    const char* end = name.c_str() + name.size();
    double ms = 0.0;
    const auto r = std::from_chars(text, end, ms);
    if (r.ec != std::errc{} || r.ptr != end || !(ms >= 1.0 && ms <= kMaxTimeLimitMs))
      throw host::InputError("--planner '" + name.substr(0, 40) + "': the time limit MS of " + base +
                       ":MS must be a number of milliseconds in [1, 60000]");
    spec.time_limit_ms = ms;
  }
  out = spec;
  return true;
}

OmplPlanner::OmplPlanner(const OmplSpec& spec) : spec_(spec) {
  for (const NamedAlgorithm& a : kAlgorithms)
    if (a.algorithm == spec.algorithm) name_ = a.name;
  // Errors only: OMPL's progress lines would interleave with dqp-sim's output.
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
}

Status OmplPlanner::find_path(const PlanInput& in, Rng& rng, Vector<Vec3>& raw, PlanReport& report) {
  // The core is built without exceptions: none may cross back into it.
  try {
    const GridMap& map = in.map;
    const GridGeometry& g = map.geometry();
    const int dim = map.is_3d() ? 3 : 2;
    const double z = in.start.z();
    const double radius = map.safety().robot_radius;
    auto space = std::make_shared<ob::RealVectorStateSpace>(dim);
    ob::RealVectorBounds bounds(dim);
    const int cells[3] = {g.nx, g.ny, g.nz};
    for (int d = 0; d < dim; ++d) {
      bounds.setLow(d, g.origin[d]);
      bounds.setHigh(d, g.origin[d] + cells[d] * g.resolution);
    }
    space->setBounds(bounds);
    space->setStateSamplerAllocator(
        [&rng](const ob::StateSpace* s) -> ob::StateSamplerPtr { return std::make_shared<SeededSampler>(s, rng); });
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker([&map, radius, dim, z](const ob::State* s) {
      const Vec3 p = to_point(s, dim, z);
      return map.contains(p) && map.point_clearance(p, radius) >= radius;
    });
    si->setMotionValidator(std::make_shared<SegmentValidator>(si, map, radius, dim, z));
    si->setup();

    ob::ScopedState<> start(space), goal(space);
    for (int d = 0; d < dim; ++d) {
      start[d] = in.start[d];
      goal[d] = in.goal[d];
    }
    auto problem = std::make_shared<ob::ProblemDefinition>(si);
    constexpr double kGoalTolerance = 1e-6;  // the goal itself: plan_path validated it
    problem->setStartAndGoalStates(start, goal, kGoalTolerance);
    problem->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
    ob::PlannerPtr planner = make_planner(spec_.algorithm, si);
    planner->setProblemDefinition(problem);
    planner->setup();
    const ob::PlannerTerminationCondition stop = ob::plannerOrTerminationCondition(
        ob::timedPlannerTerminationCondition(spec_.time_limit_ms / 1000.0),
        ob::PlannerTerminationCondition([&in] { return in.deadline_expired(); }));
    const ob::PlannerStatus status = planner->solve(stop);
    report.deadline_cut = in.deadline_expired();
    ob::PlannerData data(si);
    planner->getPlannerData(data);
    report.tree_size = static_cast<int>(data.numVertices());
    if (status != ob::PlannerStatus::EXACT_SOLUTION || !problem->hasExactSolution()) return Status::kNoPath;
    const auto* path = problem->getSolutionPath()->as<og::PathGeometric>();
    raw.clear();
    for (std::size_t i = 0; i < path->getStateCount(); ++i)
      if (!raw.push_back(to_point(path->getState(i), dim, z))) return Status::kCapacityExceeded;
    if (raw.size() < 2) return Status::kNoPath;
    raw.front() = in.start;  // within kGoalTolerance: exact endpoints for the refinement
    raw.back() = in.goal;
    report.best_cost = path->length();
    return Status::kOk;
  } catch (const std::exception&) {
    return Status::kNoPath;
  }
}

}  // namespace dqp::sim
