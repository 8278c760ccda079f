#pragma once
// The dqp-sim subcommands; each stores its exit status in exit_code. plan and
// fly also run as functions, so bench can call them for many seeds.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include <dqp/sim/cli_common.hpp>
#include <dqp/sim/run_result.hpp>

namespace dqp::sim {

struct PlanArgs {
  std::string world = "indoor";
  std::string start, goal;
  PlannerOptions planner;
  std::string path_csv, report_json, svg;
  // Q-learning: retrain on the same seed with checkpoints and report the
  // iteration efficiency (cmd_plan.cpp, docs/dynamic-iterations.md).
  bool efficiency = false;
};

struct FlyArgs {
  std::string world = "indoor";
  std::string start, goal;
  PlannerOptions planner;
  FlightOptions flight;
  double max_time = 300.0;
  double wind = 0.0;
  // "lidar": the RPLidar model below; "paper": the sensor of the paper's
  // framework, which reveals every obstacle in line of sight, with no range
  // limit (its unknown-world numbers were measured with it).
  std::string sensor = "lidar";
  int beams = 360;
  double lidar_range = 10.0;
  double lidar_rate = 10.0;
  double lidar_noise = 0.02;
  double lidar_dropout = 0.01;
  int movers = 0;             // random movers added to the world's (placed by the seed)
  double mover_speed = 1.4;   // m/s, theirs
  double plan_latency = 0.0;  // s of simulated time a new plan takes to take effect (in-process only)
  bool quiet = false;
  // Over a CAN bus: the simulator plays vehicle and LIDAR against a separate
  // dqp-node; --node-args prints that node's options for this flight.
  std::string bus;
  bool node_args = false;
  double node_wait_s = 30.0;  // for the node's first heartbeat
  std::string bus_log_note;   // where the run's candump log is, for the report
  std::string rplidar_pty;    // the LIDAR played as an RPLIDAR on a pseudo-terminal linked here, not on the bus
  std::string truth_map;      // write the world's truth here as a ROS map (for dqp-node --lidar sim:), and exit
  std::string unplug;         // "T,D": no vehicle state and no scans from T s for D s
  // Bus faults the vehicle's end injects (--bus only): frames lost at random
  // both ways, its own frames corrupted, a flood of unknown frames.
  double bus_drop = 0.0;      // probability per frame
  double bus_corrupt = 0.0;   // probability per frame sent
  std::string bus_flood;      // "T,D": unknown frames at the bus's full rate from T s for D s
  double bus_attack = -1.0;   // the rogue sender from this time on (BusFaults::attack_at)
  double state_delay_ms = 0.0;  // the vehicle state goes out this late (BusFaults::state_delay_s)
  std::string key;            // the bus key file; with --bus, it or --insecure is needed
  bool insecure = false;
  double clock_skew_ms = 100.0;
  std::string report_json, trace_csv, svg;
};

// Run once; fill `report` (the JSON the --report option writes) and `result`
// (what bench summarises); return the exit status. `print`: the one-line
// summary on stdout and the reason on stderr.
int run_plan(const PlanArgs& a, nlohmann::json& report, RunResult& result, bool print);
int run_fly(const FlyArgs& a, nlohmann::json& report, RunResult& result, bool print);

// The vehicle, sensor and mission options of fly (bench --mode fly takes them too),
// and the ones a run changed from their defaults, as " name=value ...".
void add_vehicle_options(CLI::App& cmd, FlyArgs& a);
// Throws InputError for a vehicle or sensor option outside its range.
void check_vehicle_options(const FlyArgs& a);
std::string vehicle_options_changed(const FlyArgs& a);

void register_plan(CLI::App& app, int& exit_code);
void register_fly(CLI::App& app, int& exit_code);
void register_bench(CLI::App& app, int& exit_code);
void register_draw_log(CLI::App& app, int& exit_code);

}  // namespace dqp::sim
