#pragma once
// The online mission (paper Sec. 4.1), the same code in dqp-sim and dqp-node:
// every scan updates the map; the remaining trajectory is checked against the
// updated map and, when it now collides, the planner replans from the
// vehicle's state: from where it can stop on its current trajectory, so what it
// flies is always a checked trajectory; the trajectory is turned into
// setpoints. OS-free: the caller feeds scans and the vehicle's position and
// velocity with timestamps, and may give a Clock to time plans.
//
// Plans run through a PlanExecutor (plan_job.hpp): at once on the caller's
// thread, or on a planner thread while update() keeps returning setpoints on
// the checked part of the old trajectory (the vehicle brakes to a stop where
// the new plan will join it). Each plan may have a deadline; a plan cut by it
// with nothing to show leaves the vehicle holding there and is retried.
#include <cstdint>

#include <dqp/clock.hpp>
#include <dqp/mission/plan_job.hpp>
#include <dqp/planners/planning.hpp>
#include <dqp/map/scan.hpp>

namespace dqp {

struct MissionParams {
  double cruise_speed = 2.0;      // m/s (the paper: 1-2 m/s conventional, 4 m/s fast)
  double flight_height = 3.2;     // m, 2D missions (the paper's)
  double goal_tolerance = 0.3;    // m
  // Setpoint lead along the trajectory. Small: the setpoint also carries the
  // velocity, and a position lead on top of it makes the vehicle fly faster
  // than the cruise speed (by kp * lead / kv).
  double lookahead_m = 0.1;
  double max_lateral_accel = 2.0; // m/s^2: speed limit in curves, sqrt(a / curvature)
  double max_decel = 1.5;         // m/s^2: slowing for the goal and for unseen space
  double min_speed = 0.25;        // m/s: the governor never stops the vehicle outright
  // The braking a replan counts on. A replan starts where the vehicle can stop
  // on its current trajectory at this deceleration, so the vehicle always flies
  // a checked trajectory, whatever its momentum (harder than max_decel, which
  // is the comfortable braking of the speed governor).
  double brake_decel = 3.0;       // m/s^2
  int max_plan_attempts = 3;      // a failed plan is retried with a new seed before the mission fails
  // No path left mid-flight: the vehicle holds where its trajectory stops and
  // plans again whenever a scan frees cells (the map changes its mind: a
  // passage someone stood in), for this long before the mission fails. 0: fail at once.
  double blocked_wait_s = 10.0;   // s
  // The robot's own radius, when the map's (the planning radius) adds a
  // margin to it: a plan that finds no path keeping the margin (or starts or
  // ends within it) is made again at this radius, so a passage the robot
  // fits is not closed by the margin alone. 0: never. With it, the path
  // check that starts a replan allows half the margin: a trajectory planned
  // with the margin is replanned when an obstacle comes within
  // (robot radius + planning radius) / 2 of it, not at the first LIDAR
  // return that is a noise sigma nearer than the wall's earlier returns.
  double tight_radius = 0.0;      // m
  double tight_speed_factor = 0.5;  // of the cruise speed, along a trajectory planned at tight_radius
  bool charge_plan_time = false;  // a new trajectory takes effect only after its measured planning time
  // A fixed planning latency, in mission time, added to the charged time: a
  // simulated mission with it is as deterministic as without, and a range of
  // latencies shows which routes a slower planner may take.
  double plan_latency_s = 0.0;
  // A plan's wall-clock deadline, measured with the mission's clock; 0: none
  // (simulated time, where planning takes no time unless charged).
  double plan_deadline_ms = 0.0;
  std::uint64_t seed = 1;
};

enum class MissionState { kFlying, kReached, kFailed };

struct Setpoint {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double yaw = 0.0;
};

struct PlanEvent {
  double t_s = 0.0;        // mission time the plan started
  double plan_ms = 0.0;    // measured (0 without a clock)
  Vec3 from = Vec3::Zero();
  bool ok = false;
  Status status = Status::kNoPath;
  bool deadline_cut = false;
  int episodes = 0;        // Q-learning episodes of the plan
};

class Mission {
 public:
  // The map must be configured (usually all unknown); the objects stay owned
  // by the caller and must outlive the mission. Starts the first plan; with
  // an inline executor (the default) it has finished when begin() returns,
  // and its status is returned (kOk while a planner thread still works on it).
  // `plan_map` holds the snapshot each plan works on.
  Status begin(GridMap& map, Planner& planner, PathRefiner& refiner, PlanOutput& work, const RefineParams& refine,
               const Vec3& start, const Vec3& goal, const MissionParams& params, const Clock* clock,
               PlanExecutor* executor = nullptr, GridMap* plan_map = nullptr);
  // A new goal mid-flight (or after reaching or failing the last one): taken
  // at once and replanned to from the vehicle's state.
  void retarget(double t, const Vec3& position, const Vec3& velocity, const Vec3& goal);

  // A scan: map update; the trajectory is re-checked at the next update().
  ScanUpdate on_scan(const Scan& scan);
  // Plan again at the next update, even if nothing on the trajectory is
  // blocked (the reflex braked for something off the map's view); with
  // `from_vehicle`, from where the vehicle is rather than where braking on
  // the trajectory ends (the reflex took it off the trajectory).
  void request_replan(bool from_vehicle = false) {
    plan_requested_ = true;
    from_vehicle_next_ = from_vehicle_next_ || from_vehicle;
  }
  bool replan_requested() const { return plan_requested_; }
  // Control tick at mission time t with the vehicle's position and velocity:
  // replans when the remaining trajectory collides, returns the setpoint to fly.
  Setpoint update(double t, const Vec3& position, const Vec3& velocity);

  MissionState state() const { return state_; }
  const char* failure_reason() const { return failure_; }
  const Trajectory& trajectory() const { return active_; }
  // The vehicle flies active_[0 .. flyable_end()): less than the whole while a
  // replan runs (it brakes to a stop where the new plan will join).
  std::size_t flyable_end() const { return end_; }
  std::size_t progress_index() const { return progress_; }  // the trajectory sample the vehicle is at
  bool planning() const { return job_running_; }
  const Vec3& goal() const { return goal_; }
  int deadline_overruns() const { return deadline_overruns_; }
  // The output of the most recent plan (raw, pruned, trajectory, report) and a
  // counter the caller can watch to collect every plan. The output is the
  // planner's while planning() is true: read it only when that is false.
  const PlanOutput& last_plan() const { return *work_; }
  const PlanEvent& last_plan_event() const { return last_event_; }
  int plans() const { return plans_; }
  // Plan jobs whose result the mission has taken (each may hold several attempts).
  std::uint32_t plans_taken() const { return plans_taken_; }
  int replans() const { return plans_ > 0 ? plans_ - 1 : 0; }
  int new_obstacle_cells() const { return new_obstacles_; }
  double plan_ms_min() const { return plan_ms_min_; }
  double plan_ms_max() const { return plan_ms_max_; }
  double plan_ms_mean() const { return plans_ > 0 ? plan_ms_sum_ / plans_ : 0.0; }
  double progress_s() const { return progress_s_; }

 private:
  static constexpr std::size_t kFromVehicle = static_cast<std::size_t>(-1);

  // Starts a plan for when the remaining trajectory is blocked at sample
  // `blocked` (end_ for a plan asked for regardless, such as a new goal).
  void start_plan(double t, const Vec3& position, const Vec3& velocity, std::size_t blocked);
  // Takes the finished job's result: a pending trajectory, a retry, or failure.
  void finish_plan();
  // After a plan found no path at mission time t: true while the mission
  // holds for a passage to open (MissionParams::blocked_wait_s).
  bool hold_for_passage(double t);
  // Polls the executor; true when a job has just finished and was taken.
  bool collect_plan();
  // Index of the first sample of t[from + 1 .. end) that the vehicle cannot
  // reach from the one before it keeping `radius` clear; `end` when none.
  std::size_t first_blocked(const Vector<TrajectorySample>& t, std::size_t from, std::size_t end, double radius) const;
  // ... on the active trajectory ahead of the vehicle, at its check radius.
  std::size_t first_blocked() const;
  // The first sample ahead where the vehicle, braking from `speed`, has
  // stopped; kFromVehicle when that is not before `blocked`.
  std::size_t stopping_sample(double speed, std::size_t blocked) const;
  // pending_ = active_[progress_ .. commit] (none for kFromVehicle) followed by
  // the new plan, with the turn at the junction marked for the speed governor.
  [[nodiscard]] bool build_pending(std::size_t commit, const Vec3& velocity);
  void adopt(const Trajectory& t, const Vec3& position);
  // Makes the planned trajectory active once its (charged) planning time is over.
  bool adopt_pending(double t, const Vec3& position);
  std::size_t nearest_ahead(const Vector<TrajectorySample>& t, std::size_t from, std::size_t end, const Vec3& p) const;
  double speed_at(std::size_t index) const;
  Vec3 flat(const Vec3& p) const;

  GridMap* map_ = nullptr;
  Planner* planner_ = nullptr;
  PathRefiner* refiner_ = nullptr;
  PlanOutput* work_ = nullptr;
  RefineParams refine_{};
  MissionParams params_{};
  const Clock* clock_ = nullptr;
  InlineExecutor inline_executor_;
  PlanExecutor* executor_ = nullptr;
  GridMap* plan_map_ = nullptr;
  PlanJob job_;
  bool job_running_ = false;
  double job_t_ = 0.0;                     // mission time the running job was asked for
  Vec3 job_velocity_ = Vec3::Zero();       // the vehicle's velocity then
  std::size_t job_commits_[PlanJob::kMaxStarts]{};  // sample of each start (kFromVehicle: the vehicle)
  bool plan_requested_ = false;            // plan even if nothing blocks (new goal, retry)
  bool from_vehicle_next_ = false;         // the next plan starts at the vehicle first
  // No path: since when the mission holds for one (< 0: it does not), and
  // whether a scan freed cells since the last try.
  double blocked_since_ = -1.0;
  bool freed_since_try_ = false;
  int deadline_overruns_ = 0;
  std::size_t end_ = 0;
  Vec3 goal_ = Vec3::Zero();
  MissionState state_ = MissionState::kFailed;
  const char* failure_ = "not started";
  Trajectory active_;
  Trajectory pending_;
  bool has_pending_ = false;
  double pending_ready_t_ = 0.0;
  std::size_t progress_ = 0;    // index of the active sample nearest the vehicle
  double progress_s_ = 0.0;
  bool map_changed_ = false;
  int plans_ = 0;
  std::uint32_t plans_taken_ = 0;
  int new_obstacles_ = 0;
  double plan_ms_min_ = 0.0, plan_ms_max_ = 0.0, plan_ms_sum_ = 0.0;
  PlanEvent last_event_{};
  bool tight_next_ = false;     // the next plan is made at params_.tight_radius
  bool job_tight_ = false;      // the running (or last) job was
  bool pending_tight_ = false;  // the pending trajectory (or the part kept of the old one) was planned tight
  bool active_tight_ = false;   // ... and the active one
  std::size_t pending_unchecked_ = 0;  // samples before this one are not path-checked
  std::size_t active_unchecked_ = 0;
  double check_radius(bool tight) const;
};

}  // namespace dqp
