// libFuzzer target: the online mission fed a random sequence of scans,
// vehicle states (positions, velocities and times, in order or not, finite
// or not) and new goals, with a planner the input picks. Any crash,
// sanitizer report, or a setpoint that is not finite while every input was,
// is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>

#include <dqp/mission/mission.hpp>
#include <dqp/planners/planning.hpp>
#include "fuzz_input.hpp"

namespace {

using namespace dqp;

struct Rig {
  GridMap map;
  PlannerSet planners;
  PlanOutput work;
  Mission mission;
  Scan scan;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auto rig = std::make_unique<Rig>();
  fuzz::Input in(data, size);
  // A 10 x 10 m map at 0.5 m: small, so that each input runs in milliseconds.
  GridGeometry g;
  g.nx = g.ny = 20;
  g.resolution = 0.5;
  if (rig->map.configure(g, SafetyParams{}) != Status::kOk) fuzz::broken("fuzz_mission", "the map does not configure");
  rig->map.update_layers();
  constexpr const char* kPlanners[] = {"astar", "dynamic-q", "rrt", "pso", "fixed-q:50"};
  PlannerSpec spec;
  if (!parse_planner(in.pick(kPlanners), spec)) fuzz::broken("fuzz_mission", "a planner name");
  Planner& planner = rig->planners.select(spec);
  rig->planners.q.params().max_episodes = 200;  // keeps each input fast; the cap is part of the contract
  MissionParams mp;
  mp.seed = in.byte();
  auto point = [&] { return Vec3(in.number(-1, 11), in.number(-1, 11), 0.0); };
  Vec3 position = point();
  const Vec3 goal = point();
  (void)rig->mission.begin(rig->map, planner, rig->planners.refiner, rig->work, {}, position, goal, mp, nullptr);
  double t = 0.0;
  for (int op = 0; op < 80 && !in.empty(); ++op) {
    switch (in.byte() % 4) {
      case 0: {  // a scan from somewhere near the vehicle
        Scan& s = rig->scan;
        s.origin = position + Vec3(in.number(-2, 2), in.number(-2, 2), 0.0);
        s.yaw = in.number(-4, 4);
        s.angle_min = -3.14159;
        s.angle_increment = 2 * 3.14159 / 64;
        s.range_max = in.number(0, 20);
        s.beams = 64;
        for (int i = 0; i < s.beams; ++i) s.ranges[i] = in.byte() < 24 ? in.raw<float>() : static_cast<float>(in.number(0, 12));
        s.stamp_s = t;
        (void)rig->mission.on_scan(s);
        break;
      }
      case 1: {  // the vehicle's state and a control tick
        t += in.byte() < 16 ? in.number(-1, 1) : 0.02;
        position = point();
        const Vec3 velocity(in.number(-3, 3), in.number(-3, 3), 0.0);
        const Setpoint sp = rig->mission.update(t, position, velocity);
        const bool inputs_finite = std::isfinite(t) && position.allFinite() && velocity.allFinite();
        if (inputs_finite && (!sp.position.allFinite() || !sp.velocity.allFinite() || !std::isfinite(sp.yaw)))
          fuzz::broken("fuzz_mission", "a setpoint that is not finite from finite inputs");
        break;
      }
      case 2: {  // a new goal
        rig->mission.retarget(t, position, Vec3::Zero(), point());
        break;
      }
      default: {  // many ticks of flying the setpoints, as a vehicle would
        for (int k = 0; k < 25; ++k) {
          t += 0.02;
          const Setpoint sp = rig->mission.update(t, position, Vec3::Zero());
          if (!sp.position.allFinite()) break;
          position = sp.position;
        }
        break;
      }
    }
    const MissionState st = rig->mission.state();
    if (st != MissionState::kFlying && st != MissionState::kReached && st != MissionState::kFailed)
      fuzz::broken("fuzz_mission", "a mission state out of its enum");
  }
  return 0;
}
