#pragma once
// The picture of a mission (SVG): the map as the LIDAR found it, the truth
// where it is known, each plan, the flown path, the setpoints, and beside it
// the plan times (over a bus) or the reward curves (in-process). One drawing
// for `dqp-sim fly` and for a replayed bus log (`dqp-sim draw-log`).
#include <string>
#include <vector>

#include <dqp/map/grid_map.hpp>
#include <dqp/mission/mission.hpp>
#include <dqp/protocol/messages.hpp>
#include <dqp/sim/movers.hpp>
#include <dqp/sim/truth_map.hpp>

namespace dqp::sim {

// What the picture and the report keep of each plan.
struct PlanRecord {
  PlanEvent event;
  int episodes = 0;
  int window = 0;
  ComplexityTerms complexity;  // W's terms (in process only; the bus carries W alone)
  std::vector<float> rewards;
  std::vector<Vec3> trajectory;
};

// Plan records from the node's status messages (a flight over the bus, or its
// log): each status that counts more plans than `seen` adds a record per new
// plan, at time `t` from `where`. The newest carries what the status says of
// it (time, episodes, whether it found a path); any before it, made between
// two status messages, are only counted.
void add_plans_from_status(const protocol::PlannerStatus& status, double t, const Vec3& where, int& seen,
                           std::vector<PlanRecord>& plans);

struct MissionPicture {
  const TruthMap* truth = nullptr;  // null: not known (a real flight's log)
  double x0 = 0, y0 = 0, width = 1, height = 1;  // the world drawn, m
  const GridMap* map = nullptr;     // occupied cells: obstacles the LIDAR found
  const std::vector<PlanRecord>* plans = nullptr;
  const std::vector<Vec3>* setpoint_trail = nullptr;  // dashed; may be empty
  const std::vector<Vec3>* flown_path = nullptr;
  const std::vector<Mover>* movers = nullptr;         // their tracks over the mission; may be null
  const std::vector<Vec3>* reflex_points = nullptr;   // where the reflex began to brake; may be null
  Vec3 start = Vec3::Zero(), goal = Vec3::Zero();
  bool collision = false;
  bool over_bus = false;  // plan-time bars (the bus carries no trajectories) instead of reward curves
  double mission_s = 0;
  std::string caption;
  std::string setpoint_label = "(re)plan points; dashed: setpoints from dqp-node";
};

// Writes the picture; throws InputError when the file cannot be written.
void draw_mission(const MissionPicture& p, const std::string& svg_path);

}  // namespace dqp::sim
