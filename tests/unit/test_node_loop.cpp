// The node loop over the in-memory loopback CAN port: the same loop, link and
// codec as dqp-node on a real bus, with a test vehicle on the other end that
// flies the setpoints it gets and sends state and scans of a small world.
#include <gtest/gtest.h>

#include <sched.h>

#include <cmath>
#include <memory>
#include <vector>

#include <dqp/board.hpp>
#include <dqp/hal/can_vehicle_link.hpp>
#include <dqp/hal/heap_watch.hpp>
#include <dqp/test/loopback_can.hpp>
#include <dqp/hal/plan_thread.hpp>
#include <dqp/hal/rplidar_sensor.hpp>
#include <dqp/hal/sensor_vehicle_link.hpp>
#include <dqp/test/fake_rplidar.hpp>
#include <dqp/node/node_loop.hpp>
#include <dqp/protocol/scan_transfer.hpp>

namespace dqp {

namespace {

using protocol::CommandAction;
using protocol::NodeMode;

// A 20 m x 10 m room with a wall across the middle (x = 10 m, y from 0 to
// 7 m): the way to the far side is round its end.
double cast_ray(const Vec3& p, double angle, double range) {
  const double c = std::cos(angle), s = std::sin(angle);
  double best = range;
  auto hit_x = [&](double x, double y0, double y1) {  // a vertical wall
    if (std::fabs(c) < 1e-12) return;
    const double d = (x - p.x()) / c;
    const double y = p.y() + d * s;
    if (d > 0 && y >= y0 && y <= y1) best = std::min(best, d);
  };
  auto hit_y = [&](double y, double x0, double x1) {  // a horizontal wall
    if (std::fabs(s) < 1e-12) return;
    const double d = (y - p.y()) / s;
    const double x = p.x() + d * c;
    if (d > 0 && x >= x0 && x <= x1) best = std::min(best, d);
  };
  hit_x(0.0, 0, 10);
  hit_x(20.0, 0, 10);
  hit_y(0.0, 0, 20);
  hit_y(10.0, 0, 20);
  hit_x(10.0, 0, 7);
  return best;
}

struct Rig {
  test::LoopbackCanPair bus;
  hal::CanVehicleLink link{bus.a};
  std::unique_ptr<NodeStorage> storage = std::make_unique<NodeStorage>();
  std::unique_ptr<PlannerSet> planners = std::make_unique<PlannerSet>();
  NodeLoop node;
  std::unique_ptr<Scan> scan = std::make_unique<Scan>();
  CanFrame frames[protocol::kMaxScanFrames];

  // The vehicle: it flies exactly where the setpoints say.
  Vec3 position{1.5, 2.5, 3.2};
  Vec3 velocity = Vec3::Zero();
  double t = 0.0;
  std::uint16_t scan_seq = 0;
  bool unplugged = false;
  // A disc of 0.3 m that appears at `popup` when popup_at >= 0 (s).
  Vec3 popup = Vec3::Zero();
  double popup_at = -1.0;
  hal::PlanThread* planner_thread = nullptr;  // when set, each step waits for its plan
  // When set, the node reads its own RPLIDAR through `own_lidar`, which this
  // vehicle plays (a turn every 0.1 s, cast from where it is) instead of
  // sending scans on the bus.
  test::FakeRplidar* lidar_device = nullptr;
  hal::SensorVehicleLink* own_lidar = nullptr;
  // What the vehicle saw from the node.
  std::vector<std::pair<double, protocol::SetpointMsg>> setpoints;
  std::vector<double> heartbeats;
  std::vector<std::pair<double, protocol::PlannerStatus>> statuses;

  explicit Rig(PlanExecutor& executor, const char* planner = "astar") {
    GridGeometry g;
    g.nx = 40;
    g.ny = 20;
    g.resolution = 0.5;
    SafetyParams safety;
    safety.robot_radius = 0.55;
    EXPECT_EQ(storage->map.configure(g, safety), Status::kOk);
    storage->map.fill(CellState::kUnknown);
    PlannerSpec spec;
    EXPECT_TRUE(parse_planner(planner, spec));
    NodeParams params;
    node.configure(*storage, planners->select(spec), planners->refiner, executor, nullptr, params);
  }

  void send(const protocol::MissionCommand& c) {
    bus.b.set_time_us(std::llround(t * 1e6));
    CanFrame f;
    ASSERT_EQ(protocol::encode(c, f), Status::kOk);
    ASSERT_EQ(bus.b.send(f), hal::CanResult::kOk);
  }
  void go_to(const std::vector<Vec3>& points, std::uint8_t seq) {
    for (std::size_t i = 0; i < points.size(); ++i)
      send({seq, CommandAction::kGoto, static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(points.size()), points[i]});
  }
  void start(std::uint8_t seq) { send({seq, CommandAction::kStart, 0, 0, Vec3::Zero()}); }

  // Runs until `until` in steps of 10 ms: the vehicle sends state at 50 Hz
  // and a 180-beam scan at 10 Hz, the node steps, the vehicle takes its frames.
  void run(double until) {
    for (; t < until - 1e-9; t += 0.01) {
      const long tick = std::lround(t * 100);
      bus.b.set_time_us(std::llround(t * 1e6));  // the receive time the node sees
      if (!unplugged && tick % 2 == 0) {
        CanFrame f;
        ASSERT_EQ(protocol::encode(protocol::VehicleState{t, position, velocity, 0.0}, f), Status::kOk);
        ASSERT_EQ(bus.b.send(f), hal::CanResult::kOk);
      }
      if (!unplugged && tick % 10 == 0 && lidar_device != nullptr) {
        lidar_device->turn([this](double cw_deg) {
          const double r = cast_ray(position, -cw_deg * M_PI / 180.0, 10.0);
          return r >= 10.0 ? 0.0 : r;  // the device's "no measurement"
        });
      } else if (!unplugged && tick % 10 == 0) {
        scan->beams = 180;
        scan->origin = position;
        scan->angle_min = -M_PI;
        scan->angle_increment = 2 * M_PI / 180;
        scan->range_max = 10.0;
        for (int i = 0; i < 180; ++i) {
          const double a = -M_PI + i * scan->angle_increment;
          double r = cast_ray(position, a, 10.0);
          if (popup_at >= 0 && t >= popup_at - 1e-9) {  // the disc: the nearer root ahead
            const double rx = position.x() - popup.x(), ry = position.y() - popup.y();
            const double b = rx * std::cos(a) + ry * std::sin(a), d = b * b - (rx * rx + ry * ry - 0.09);
            if (d >= 0 && -b - std::sqrt(d) > 0) r = std::min(r, -b - std::sqrt(d));
          }
          scan->ranges[i] = static_cast<float>(r);
        }
        std::size_t n = 0;
        ASSERT_EQ(protocol::scan_to_frames(*scan, scan_seq++, frames, protocol::kMaxScanFrames, n), Status::kOk);
        for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(bus.b.send(frames[i]), hal::CanResult::kOk);
      }
      {
        // The node's side of a step: the heap budget's interposer counts what it allocates (0).
        const hal::HeapWatchScope node_side;
        hal::PumpedLink& inputs = own_lidar != nullptr ? static_cast<hal::PumpedLink&>(*own_lidar) : link;
        inputs.pump(0);
        node.step(t, inputs);
        while (planner_thread != nullptr && !planner_thread->finished()) sched_yield();  // deterministic plans
      }
      CanFrame f;
      while (bus.b.receive(f, 0) == hal::CanResult::kOk) {
        if (f.id == protocol::kSetpointId) {
          protocol::SetpointMsg sp;
          ASSERT_EQ(protocol::decode(f, sp), Status::kOk);
          setpoints.emplace_back(t, sp);
          // Perfect tracking, at most the setpoint's speed.
          velocity = sp.velocity;
          const Vec3 step = sp.position - position;
          const double reach = std::max(0.3, sp.velocity.norm()) * 0.02;  // one setpoint period
          position += step.norm() > reach ? Vec3(step * (reach / step.norm())) : step;
        } else if (f.id == protocol::kHeartbeatId) {
          heartbeats.push_back(t);
        } else if (f.id == protocol::kPlannerStatusId) {
          protocol::PlannerStatus s;
          ASSERT_EQ(protocol::decode(f, s), Status::kOk);
          statuses.emplace_back(t, s);
        }
      }
    }
  }
  int setpoints_between(double a, double b) const {
    int n = 0;
    for (const auto& [at, sp] : setpoints) n += sp.time_s >= a - 1e-6 && sp.time_s < b - 1e-6;  // by the node's clock
    return n;
  }
};

TEST(NodeLoop, FliesRoundTheWallToTheGoalWithEveryOutputAtItsRate) {
  InlineExecutor plans;
  Rig rig(plans);
  rig.run(0.5);
  EXPECT_EQ(rig.node.mode(), NodeMode::kIdle);  // no goal yet: holding
  EXPECT_GE(rig.setpoints.size(), 24u);
  rig.go_to({{17.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(40.0);
  EXPECT_EQ(rig.node.mode(), NodeMode::kReached) << rig.node.failure_reason();
  EXPECT_LT((rig.position - Vec3(17.0, 2.5, 3.2)).head<2>().norm(), 0.5);
  EXPECT_GE(rig.node.mission().replans(), 1);  // the wall's far side was unknown at the start
  // 50, 10 and 5 Hz over any full second.
  EXPECT_EQ(rig.setpoints_between(10.0, 11.0), 50);
  int hb = 0;
  for (double at : rig.heartbeats) hb += at >= 10.0 && at < 11.0;
  EXPECT_EQ(hb, 10);
  int st = 0;
  for (const auto& s : rig.statuses) st += s.first >= 10.0 && s.first < 11.0;
  EXPECT_EQ(st, 5);
  const protocol::PlannerStatus& last = rig.statuses.back().second;
  EXPECT_EQ(last.mode, NodeMode::kReached);
  EXPECT_EQ(last.command_seq, 1);
  EXPECT_GE(last.plans, 2);
  EXPECT_EQ(last.rejected_frames, 0u);
  EXPECT_EQ(last.dropped_scans, 0u);
  EXPECT_GT(last.scans, 300);
}

// The node's flight configuration over the loopback port: CAN link, codec,
// dynamic-q on the planner thread (on its own static stack, as in dqp-node).
// The heap budget runs this test under its malloc interposer: no allocation
// in any node-side step, planner thread included.
TEST(NodeLoop, AMissionOnThePlannerThreadTakesNoHeap) {
#if defined(__SANITIZE_ADDRESS__)
  // ASan's redzones and -O0 frames need far more than the release build the budget sizes.
  alignas(64) static std::byte stack[4096 * 1024];
#else
  alignas(64) static std::byte stack[board::kPLANNER_STACK_KB * 1024];  // the board's, as in dqp-node
#endif
  hal::PlanThread plans;
  int error = 0;
  ASSERT_TRUE(plans.launch(stack, error)) << error;
  Rig rig(plans, "dynamic-q");
  rig.planner_thread = &plans;
  rig.go_to({{17.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(40.0);
  EXPECT_EQ(rig.node.mode(), NodeMode::kReached) << rig.node.failure_reason();
  EXPECT_GE(rig.node.mission().replans(), 1);
}

TEST(NodeLoop, LostInputsHoldWithin200msAndTheMissionResumes) {
  InlineExecutor plans;
  Rig rig(plans);
  rig.go_to({{17.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(3.0);
  ASSERT_EQ(rig.node.mode(), NodeMode::kFlying);
  rig.unplugged = true;  // the last state went out at t = 2.98
  const Vec3 last_known = rig.position;
  rig.run(4.0);
  // The first setpoint that holds (no velocity, at the last known position).
  double hold_at = -1;
  for (const auto& [at, sp] : rig.setpoints)
    if (at > 2.98 && sp.velocity.norm() < 1e-9) {
      hold_at = at;
      EXPECT_LT((sp.position - last_known).norm(), 0.6);
      break;
    }
  ASSERT_GT(hold_at, 0);
  EXPECT_LE(hold_at - 3.0, 0.2 + 1e-6) << "first missing state at 3.00 s";
  EXPECT_EQ(rig.node.mode(), NodeMode::kFailsafe);
  EXPECT_EQ(rig.setpoints_between(3.5, 4.0), 25);  // holding is still 50 Hz
  bool flagged = false;
  for (const auto& [at, s] : rig.statuses) flagged |= at > 3.2 && s.mode == NodeMode::kFailsafe && (s.faults & protocol::kFaultStateTimeout);
  EXPECT_TRUE(flagged);
  rig.unplugged = false;
  rig.run(40.0);
  EXPECT_EQ(rig.node.failsafe_entries(), 1);
  EXPECT_EQ(rig.node.mode(), NodeMode::kReached) << rig.node.failure_reason();
}

// The node's own RPLIDAR falls silent mid-flight: no sweep comes, so the
// node holds on its scan timeout as for scans lost on the bus; the driver
// restarts the device, and the mission resumes with its sweeps.
TEST(NodeLoop, ASilentRplidarHoldsTheNodeAsALostScanDoesAndItsRestartResumes) {
  InlineExecutor plans;
  Rig rig(plans);
  test::FakeRplidar device;
  hal::RplidarSensor sensor(device, hal::RplidarSettings{});
  hal::SensorVehicleLink own(rig.link, sensor, [](const void* t) { return *static_cast<const double*>(t); }, &rig.t);
  rig.lidar_device = &device;
  rig.own_lidar = &own;
  rig.go_to({{17.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(3.0);
  ASSERT_EQ(rig.node.mode(), NodeMode::kFlying) << rig.node.failure_reason();
  ASSERT_GT(own.sweeps_delivered(), 20u);
  device.silent = true;
  rig.run(3.8);
  EXPECT_EQ(rig.node.mode(), NodeMode::kFailsafe) << "no sweep for 0.8 s: past the 500 ms scan timeout";
  bool flagged = false;
  for (const auto& [at, s] : rig.statuses) flagged |= at > 3.5 && (s.faults & protocol::kFaultScanTimeout);
  EXPECT_TRUE(flagged);
  rig.run(4.5);
  EXPECT_EQ(sensor.counters().restarts, 1u) << "a second of silence restarts the device";
  device.silent = false;
  rig.run(40.0);
  EXPECT_EQ(rig.node.failsafe_entries(), 1);
  EXPECT_EQ(rig.node.mode(), NodeMode::kReached) << rig.node.failure_reason();
}

// Seen in HIL on a slow VM: the vehicle's state paused before START, so
// START came during the failsafe hold; the node must begin the mission when
// the inputs are back (it used to resume a mission never begun: "failed").
TEST(NodeLoop, AStartDuringAFailsafeHoldBeginsTheMissionWhenTheInputsAreBack) {
  InlineExecutor plans;
  Rig rig(plans);
  rig.run(0.5);
  rig.unplugged = true;
  rig.run(1.0);
  ASSERT_EQ(rig.node.mode(), NodeMode::kFailsafe);
  rig.go_to({{17.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(1.5);
  EXPECT_EQ(rig.node.mode(), NodeMode::kFailsafe);  // still no state: holding
  EXPECT_FALSE(rig.node.mission_started());
  rig.unplugged = false;
  rig.run(1.6);
  EXPECT_EQ(rig.node.mode(), NodeMode::kFlying) << rig.node.failure_reason();
  EXPECT_TRUE(rig.node.mission_started());
  rig.run(40.0);
  EXPECT_EQ(rig.node.mode(), NodeMode::kReached) << rig.node.failure_reason();
  EXPECT_EQ(rig.node.failsafe_entries(), 1);
}

TEST(NodeLoop, ANewGoalMidFlightIsTakenAtOnceAndWaypointsInOrder) {
  InlineExecutor plans;
  Rig rig(plans);
  rig.go_to({{8.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(1.5);
  ASSERT_EQ(rig.node.mode(), NodeMode::kFlying) << rig.node.failure_reason();
  const int plans_before = rig.node.mission().plans();
  rig.go_to({{4.0, 8.0, 0.0}, {16.0, 8.5, 0.0}}, 2);  // a two-waypoint list replaces the goal
  rig.run(1.6);
  EXPECT_GT(rig.node.mission().plans(), plans_before);  // replanned at once
  EXPECT_EQ(rig.node.waypoint_count(), 2);
  bool passed_first = false;
  for (; rig.t < 40.0 && rig.node.mode() != NodeMode::kReached;) {
    rig.run(rig.t + 0.1);
    passed_first |= (rig.position - Vec3(4.0, 8.0, 3.2)).head<2>().norm() < 0.5;
  }
  EXPECT_TRUE(passed_first);
  EXPECT_EQ(rig.node.mode(), NodeMode::kReached);
  EXPECT_LT((rig.position - Vec3(16.0, 8.5, 3.2)).head<2>().norm(), 0.5);
  EXPECT_EQ(rig.statuses.back().second.command_seq, 2);
}

TEST(NodeLoop, HoldAndLandAreObeyed) {
  InlineExecutor plans;
  Rig rig(plans);
  rig.go_to({{17.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(2.0);
  rig.send({2, CommandAction::kHold, 0, 0, Vec3::Zero()});
  rig.run(2.5);
  EXPECT_EQ(rig.node.mode(), NodeMode::kHolding);
  const Vec3 held = rig.setpoints.back().second.position;
  rig.run(3.5);
  EXPECT_LT((rig.setpoints.back().second.position - held).norm(), 1e-9);
  rig.send({3, CommandAction::kLand, 0, 0, Vec3::Zero()});
  rig.run(4.5);
  // On the way down: each setpoint lower than the last, its velocity downward.
  const std::size_t landing = rig.setpoints.size();
  rig.run(5.5);
  ASSERT_GT(rig.setpoints.size(), landing + 10);
  for (std::size_t i = landing; i < rig.setpoints.size(); ++i) {
    const protocol::SetpointMsg& sp = rig.setpoints[i].second;
    EXPECT_LT(sp.position.z(), rig.setpoints[i - 1].second.position.z()) << i;
    EXPECT_LT(sp.velocity.z(), 0.0) << i;
  }
  rig.run(12.0);
  EXPECT_EQ(rig.node.mode(), NodeMode::kLanding);
  EXPECT_NEAR(rig.setpoints.back().second.position.z(), 0.0, 1e-9);
  EXPECT_NEAR((rig.setpoints.back().second.position - held).head<2>().norm(), 0.0, 1e-9);
}

TEST(NodeLoop, UnknownAndMalformedFramesAreCountedNotFollowed) {
  InlineExecutor plans;
  Rig rig(plans);
  rig.run(0.2);
  CanFrame junk;
  junk.id = 0x555;
  junk.len = 8;
  for (int i = 0; i < 10; ++i) ASSERT_EQ(rig.bus.b.send(junk), hal::CanResult::kOk);
  CanFrame cmd;
  ASSERT_EQ(protocol::encode(protocol::MissionCommand{}, cmd), Status::kOk);
  cmd.len = 12;  // a command of the wrong length
  ASSERT_EQ(rig.bus.b.send(cmd), hal::CanResult::kOk);
  rig.run(1.0);
  EXPECT_EQ(rig.statuses.back().second.rejected_frames, 11u);
  EXPECT_EQ(rig.node.mode(), NodeMode::kIdle);
}

// An executor that holds a plan until the test lets it finish: a planner
// thread that takes as long as the test likes.
class GatedExecutor final : public PlanExecutor {
 public:
  void start(PlanJob& job) override {
    job_ = &job;
    done_ = false;
  }
  bool finished() override {
    if (job_ != nullptr && open_ && !done_) {
      run_plan_job(*job_);
      done_ = true;
    }
    return job_ == nullptr || done_;
  }
  bool open_ = false;

 private:
  PlanJob* job_ = nullptr;
  bool done_ = true;
};

TEST(NodeLoop, ALongPlanNeverStopsTheSetpoints) {
  GatedExecutor plans;
  Rig rig(plans, "dynamic-q");
  rig.go_to({{17.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(2.0);  // the first plan "takes" two seconds
  EXPECT_TRUE(rig.node.mission().planning());
  EXPECT_EQ(rig.setpoints_between(0.0, 2.0), 100);
  EXPECT_LT((rig.position - Vec3(1.5, 2.5, 3.2)).norm(), 1e-9);  // held where it was
  plans.open_ = true;
  rig.run(40.0);
  EXPECT_EQ(rig.node.mode(), NodeMode::kReached) << rig.node.failure_reason();
}

// Braking does not wait for the planner: a disc that appears 2 m ahead of
// the vehicle at 2 m/s is braked for in the first setpoint after the scan
// that shows it, while the replan it asks for hangs on the planner thread
// (the mission stops short of the blockage; the reflex, reflex.hpp, stands by).
TEST(NodeLoop, AnObstacleAheadIsBrakedForInTheFirstSetpointAfterItsScanWithoutWaitingForThePlan) {
  GatedExecutor plans;
  plans.open_ = true;
  Rig rig(plans);
  rig.go_to({{17.0, 2.5, 0.0}}, 1);
  rig.start(1);
  rig.run(3.05);
  ASSERT_GT(rig.velocity.norm(), 1.5) << "flying";
  plans.open_ = false;  // any replan from now on hangs
  const Vec3 ahead = rig.velocity.normalized();
  rig.popup = rig.position + ahead * (2.0 + 0.3);  // its outline 2 m ahead
  rig.popup_at = 3.1;                              // the next scan
  const std::size_t before = rig.setpoints.size();
  rig.run(3.2);
  const double commanded = rig.setpoints[before].second.velocity.norm();
  double first_braked = -1.0;
  for (std::size_t i = before; i < rig.setpoints.size(); ++i)
    if (first_braked < 0 && rig.setpoints[i].second.velocity.norm() < commanded - 0.5) first_braked = rig.setpoints[i].second.time_s;
  EXPECT_GE(first_braked, 3.1 - 1e-6);
  EXPECT_LE(first_braked, 3.1 + 0.02 + 1e-6) << "the first setpoint period after the scan";
  rig.run(4.0);
  EXPECT_TRUE(rig.node.mission().planning()) << "the replan still hangs";
  EXPECT_GE((rig.position - rig.popup).norm() - 0.3 - 0.55, 0.4) << "stopped with the stop gap to spare";
}

}  // namespace

}  // namespace dqp
