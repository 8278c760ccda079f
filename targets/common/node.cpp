#include "node.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "dqp/board.hpp"
#include "dqp/capacity.hpp"
#include "dqp/hal/can_vehicle_link.hpp"
#include "dqp/hal/clock.hpp"
#include "dqp/hal/plan_thread.hpp"
#include "dqp/hal/socketcan_port.hpp"
#include "dqp/node/node_loop.hpp"
#include "flight_loop.hpp"
#include "input_error.hpp"
#include "planner_options.hpp"
#include "replay.hpp"

namespace dqp::node {

namespace {

// All planner storage is static: its size is known at link time and shows in
// the memory report and in the per-board budgets.
NodeStorage g_storage;
PlannerSet g_planners;
// The planner thread's stack, sized by the board file; the stack budget
// checks that the deepest planning call path fits in it.
alignas(64) std::byte g_planner_stack[board::kPLANNER_STACK_KB * 1024];

// The sizes the board file budgets, checked where they are fixed: at compile
// time. (The budget tests check them again from `--memory`, with one line each.)
static_assert(sizeof(GridMap) <= board::kBUDGET_BYTES_GRID_MAP, "budget bytes.grid_map: GridMap is over the board's limit");
static_assert(sizeof(QPlanner) <= board::kBUDGET_BYTES_Q_PLANNER, "budget bytes.q_planner: QPlanner is over the board's limit");
static_assert(sizeof(AStarPlanner) <= board::kBUDGET_BYTES_ASTAR, "budget bytes.astar: AStarPlanner is over the board's limit");
static_assert(sizeof(RrtPlanner) <= board::kBUDGET_BYTES_RRT, "budget bytes.rrt: RrtPlanner is over the board's limit");
static_assert(sizeof(PsoPlanner) <= board::kBUDGET_BYTES_PSO, "budget bytes.pso: PsoPlanner is over the board's limit");
static_assert(sizeof(PathRefiner) <= board::kBUDGET_BYTES_REFINER, "budget bytes.refiner: PathRefiner is over the board's limit");
static_assert(sizeof(Mission) <= board::kBUDGET_BYTES_MISSION, "budget bytes.mission: Mission is over the board's limit");
static_assert(sizeof(NodeStorage) <= board::kBUDGET_BYTES_NODE_STORAGE,
              "budget bytes.node_storage: NodeStorage is over the board's limit");

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

struct NodeOptions {
  std::string can;
  std::string area;
  PlannerOptions planner;
  FlightOptions flight;
  double input_timeout_ms = 200.0;
  double scan_timeout_ms = 500.0;
  int realtime = 0;        // SCHED_FIFO priority of the node loop; 0: normal. Planning stays background work.
  bool lock_memory = false;
  int cpu = -1, planner_cpu = -1;
  std::string report;
  ReplayOptions replay;
  double duration_s = 0.0;
  bool exit_when_done = false;
  bool memory = false;
  bool quiet = false;
};

// What --memory prints: the board's capacities and the bytes of each
// planner and of the mission state, with the names the board file budgets
// them under (budget.bytes.<name>).
void print_memory(const BoardInfo& board) {
  std::printf(
      "{\"board\": \"%s\",\n"
      " \"capacities\": {\"max_cells\": %zu, \"max_path\": %zu, \"max_episodes\": %zu, \"max_episode_trace\": %zu, "
      "\"max_tree\": %zu},\n"
      " \"bytes\": {\"grid_map\": %zu, \"q_planner\": %zu, \"astar\": %zu, \"rrt\": %zu, \"pso\": %zu, "
      "\"refiner\": %zu, \"mission\": %zu, \"plan_output\": %zu, \"node_storage\": %zu, \"planner_set\": %zu, "
      "\"planner_stack\": %zu},\n"
      " \"static_total_bytes\": %zu}\n",
      board.name, kMaxCells, kMaxPath, kMaxEpisodes, kMaxEpisodeTrace, kMaxTree, sizeof(GridMap), sizeof(QPlanner),
      sizeof(AStarPlanner), sizeof(RrtPlanner), sizeof(PsoPlanner), sizeof(PathRefiner), sizeof(Mission),
      sizeof(PlanOutput), sizeof(NodeStorage), sizeof(PlannerSet), sizeof(g_planner_stack),
      sizeof(g_storage) + sizeof(g_planners) + sizeof(g_planner_stack));
}

// "X0,Y0,X1,Y1" -> the node's all-unknown map at the planner's resolution.
void configure_map(const std::string& area, double resolution, const SafetyParams& safety) {
  double v[4];
  char tail = 0;
  if (std::sscanf(area.c_str(), "%lf,%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &v[3], &tail) != 4 ||
      !std::isfinite(v[0] + v[1] + v[2] + v[3]) || !(v[2] > v[0]) || !(v[3] > v[1]))
    throw InputError("--area '" + area + "': expected XMIN,YMIN,XMAX,YMAX in metres with XMAX > XMIN, YMAX > YMIN");
  GridGeometry g;
  const double nx = std::ceil((v[2] - v[0]) / resolution - 1e-9), ny = std::ceil((v[3] - v[1]) / resolution - 1e-9);
  if (nx * ny > static_cast<double>(kMaxCells))
    throw InputError("--area " + area + " at " + std::to_string(resolution) + " m is " + std::to_string(static_cast<long>(nx)) +
                     " x " + std::to_string(static_cast<long>(ny)) + " cells, over this board's capacity of " +
                     std::to_string(kMaxCells) + "; use a coarser --resolution or a smaller area");
  g.nx = static_cast<int>(nx);
  g.ny = static_cast<int>(ny);
  g.resolution = resolution;
  g.origin = Vec3(v[0], v[1], 0.0);
  const Status st = g_storage.map.configure(g, safety);
  if (st != Status::kOk) throw InputError(std::string("--area: cannot build the map: ") + to_string(st));
  g_storage.map.fill(CellState::kUnknown);
  g_storage.map.update_layers();
}

void apply_realtime(const NodeOptions& o, hal::PlanThread& planner) {
  if (o.realtime < 0 || o.realtime > 99) throw InputError("--realtime must be 0 (off) or a SCHED_FIFO priority 1..99");
  if (o.lock_memory && ::mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    throw InputError(std::string("--mlockall: ") + std::strerror(errno) + " (needs root or CAP_IPC_LOCK)");
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    if (::sched_setaffinity(0, sizeof set, &set) != 0) throw InputError("--cpu " + std::to_string(o.cpu) + ": " + std::strerror(errno));
  }
  if (o.planner_cpu >= 0 && !planner.pin_to_cpu(o.planner_cpu))
    throw InputError("--planner-cpu " + std::to_string(o.planner_cpu) + ": the OS refused");
  if (o.realtime > 0) {
    // Only this thread: the planner thread was created before, as a normal thread.
    sched_param p{};
    p.sched_priority = o.realtime;
    if (::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p) != 0)
      throw InputError("--realtime " + std::to_string(o.realtime) + ": " + std::strerror(errno) + " (needs root or CAP_SYS_NICE)");
  }
}

void write_report(const NodeOptions& o, const BoardInfo& board, const NodeLoop& node, const hal::CanVehicleLink& link,
                  const hal::SocketCanPort& port, const RunFigures& fig) {
  const Mission& m = node.mission();
  const bool started = node.mission_started();
  const LinkCounters c = link.counters();
  char json[2048];
  std::snprintf(json, sizeof json,
                "{\"board\": \"%s\", \"can\": \"%s\", \"mode\": \"%s\", \"failure\": \"%s\", \"runtime_s\": %.3f,\n"
                " \"plans\": %d, \"replans\": %d, \"plan_ms\": {\"min\": %.3f, \"mean\": %.3f, \"max\": %.3f},\n"
                " \"deadline_overruns\": %d, \"failsafe_holds\": %d, \"scans\": %u, \"setpoints\": %u,\n"
                " \"largest_setpoint_interval_ms\": %.3f, \"largest_loop_step_ms\": %.3f,\n"
                " \"rejected_frames\": %u, \"dropped_scans\": %u, \"partial_scans\": %u, \"lost_frames\": %u, \"send_failures\": %u,\n"
                " \"bus\": {\"state\": \"%s\", \"tx_frames\": %llu, \"rx_frames\": %llu, \"error_frames\": %llu, \"bus_off\": %llu}}\n",
                board.name, o.can.c_str(), protocol::to_string(node.mode()), node.failure_reason(), fig.runtime_s,
                started ? m.plans() : 0, started ? m.replans() : 0, started ? m.plan_ms_min() : 0.0,
                started ? m.plan_ms_mean() : 0.0, started ? m.plan_ms_max() : 0.0, started ? m.deadline_overruns() : 0,
                fig.failsafe_holds >= 0 ? fig.failsafe_holds : node.failsafe_entries(), node.scans_taken(),
                node.setpoints_sent(), fig.largest_setpoint_interval_s * 1e3,
                fig.largest_step_s * 1e3, c.rejected_frames, c.dropped_scans, c.partial_scans, c.lost_frames, link.send_failures(),
                hal::to_string(port.state()), static_cast<unsigned long long>(port.stats().tx_frames),
                static_cast<unsigned long long>(port.stats().rx_frames),
                static_cast<unsigned long long>(port.stats().error_frames),
                static_cast<unsigned long long>(port.stats().bus_off));
  if (!o.quiet) std::fputs(json, stderr);
  if (o.report.empty()) return;
  std::FILE* f = std::fopen(o.report.c_str(), "w");
  if (f == nullptr || std::fputs(json, f) < 0 || std::fclose(f) != 0)
    std::fprintf(stderr, "dqp-node: cannot write the report %s: %s\n", o.report.c_str(), std::strerror(errno));
}

// Start-up shared by flight and replay: options checked, planner chosen, the
// map and the node's parameters set. Everything the loop uses is reserved
// here; after it, no heap.
Planner& prepare(const NodeOptions& o, NodeParams& params) {
  PlannerSetup setup;
  configure_planners(o.planner, setup);
  check_flight_options(o.flight);
  for (const auto& [name, cpu] : {std::pair{"--cpu", o.cpu}, {"--planner-cpu", o.planner_cpu}})
    if (cpu < -1 || cpu >= CPU_SETSIZE)
      throw InputError(std::string(name) + " must be a CPU number 0.." + std::to_string(CPU_SETSIZE - 1));
  if (!(o.input_timeout_ms >= 20 && o.input_timeout_ms <= 10000))
    throw InputError("--input-timeout-ms must be in [20, 10000]");
  if (!(o.scan_timeout_ms >= 50 && o.scan_timeout_ms <= 10000)) throw InputError("--scan-timeout-ms must be in [50, 10000]");
  g_planners.q.params() = setup.set->q.params();
  Planner& planner = g_planners.select(setup.spec);
  configure_map(o.area, o.planner.resolution, planning_safety(setup, o.flight));
  params = make_node_params(setup, o.flight, o.planner.seed);
  params.input_timeout_s = o.input_timeout_ms * 1e-3;
  params.scan_timeout_s = o.scan_timeout_ms * 1e-3;
  params.mission.charge_plan_time = false;  // real time: a plan takes the time it takes
  return planner;
}

int fly(const BoardInfo& board, const NodeOptions& o) {
  NodeParams params;
  Planner& planner = prepare(o, params);

  hal::SocketCanPort port;
  char why[256];
  if (!port.open(o.can.c_str(), why, sizeof why)) throw InputError(std::string("--can: ") + why);
  hal::PlanThread planner_thread;
  int error = 0;
  if (!planner_thread.launch(g_planner_stack, error))
    throw InputError(std::string("cannot start the planner thread: ") + std::strerror(error));
  apply_realtime(o, planner_thread);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);

  hal::SteadyClock clock;
  hal::CanVehicleLink link(port);
  NodeLoop node;
  node.configure(g_storage, planner, g_planners.refiner, planner_thread, &clock, params);
  if (!o.quiet)
    std::fprintf(stderr, "dqp-node (%s): planning on %s, %s at %g m, %dx%d cells\n", board.name, o.can.c_str(),
                 planner.name(), o.planner.resolution, g_storage.map.geometry().nx, g_storage.map.geometry().ny);

  const std::int64_t origin_us = hal::utc_now_us() / 1'000'000 * 1'000'000;
  link.set_time_origin_us(origin_us);
  node.set_clock_origin(static_cast<std::uint32_t>(origin_us / 1'000'000));
  FlightLimits limits;
  limits.duration_s = o.duration_s;
  limits.exit_when_done = o.exit_when_done;
  const RunFigures fig = run_flight_loop(node, link, clock, origin_us, g_stop, limits);
  write_report(o, board, node, link, port, fig);
  return node.mode() == protocol::NodeMode::kFailed ? 1 : 0;
}

}  // namespace

int run(const BoardInfo& board, int argc, char** argv) {
  NodeOptions o;
  // On the vehicle every plan has a deadline: about two braking distances at
  // cruise speed; a plan cut by it flies its best path so far, or holds.
  o.flight.plan_deadline_ms = static_cast<double>(board::kPLAN_DEADLINE_MS);
  CLI::App app{std::string("dqp-node (") + board.name + ": " + board.description +
               "): the onboard Dynamic Q-planning planner. Takes vehicle state, LIDAR scans and mission commands from a "
               "CAN FD bus, sends setpoints, status and heartbeat (docs/can-protocol.md)."};
  app.add_option("--can", o.can, "SocketCAN interface of the vehicle bus (CAN FD, mtu 72), e.g. can0 or vcan0");
  app.add_option("--area", o.area, "the area the node maps and plans in: XMIN,YMIN,XMAX,YMAX, m");
  add_planner_options(app, o.planner);
  add_flight_options(app, o.flight);
  app.add_option("--input-timeout-ms", o.input_timeout_ms, "hold when the vehicle state stops for this long, ms")
      ->capture_default_str();
  app.add_option("--scan-timeout-ms", o.scan_timeout_ms, "hold when no scan arrives for this long while flying, ms")
      ->capture_default_str();
  app.add_option("--realtime", o.realtime,
                 "SCHED_FIFO priority of the node loop, 1-99 (the planner thread stays a normal thread); 0: off")
      ->capture_default_str();
  app.add_flag("--mlockall", o.lock_memory, "lock all memory (no page faults in flight)");
  app.add_option("--cpu", o.cpu, "pin the node loop to this CPU");
  app.add_option("--planner-cpu", o.planner_cpu, "pin the planner thread to this CPU");
  app.add_option("--report", o.report, "write the run's figures (JSON) here at exit (with --replay: the replay's findings)");
  app.add_option("--replay", o.replay.log,
                 "no bus: feed this candump -L log of a flight through the node loop at its recorded times, with the "
                 "flight's options; compare the setpoints with the recorded ones (exit 0 identical, 1 different)");
  app.add_option("--replay-out", o.replay.out, "with --replay: write the replayed node's frames here (candump -L)");
  app.add_option("--duration", o.duration_s, "exit after this many seconds (0: run until SIGINT/SIGTERM)")->capture_default_str();
  app.add_flag("--exit-when-done", o.exit_when_done, "exit a second after the mission is reached or has failed");
  app.add_flag("--memory", o.memory, "print the static storage of the planner (JSON, bytes) and exit");
  app.add_flag("--quiet", o.quiet, "no start-up line and no report on stderr");
  try {
    app.parse(argc, argv);
    if (o.memory) {
      print_memory(board);
      return 0;
    }
    if (o.area.empty() && !o.replay.log.empty())
      throw InputError("--replay needs the flight's options too: --area and the planner options (node-args.txt of a HIL run)");
    if (!o.replay.log.empty()) {
      if (!o.can.empty()) throw InputError("--replay runs without a bus: leave out --can");
      NodeParams params;
      Planner& planner = prepare(o, params);
      o.replay.report = o.report;
      o.replay.quiet = o.quiet;
      return replay(o.replay, board.name, g_storage, planner, g_planners.refiner, params);
    }
    if (o.can.empty()) throw InputError("--can IFACE is required (try --help)");
    if (o.area.empty()) throw InputError("--area XMIN,YMIN,XMAX,YMAX is required (dqp-sim fly --node-args prints it for a world)");
    if (!(o.duration_s >= 0) || !std::isfinite(o.duration_s)) throw InputError("--duration must be >= 0 s");
    return fly(board, o);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "dqp-node: %s (try --help)\n", e.what());
    return 2;
  } catch (const InputError& e) {
    std::fprintf(stderr, "dqp-node: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dqp-node: internal error: %s\n", e.what());
    return 3;
  }
}

}  // namespace dqp::node
