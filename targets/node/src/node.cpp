#include <dqp/target/node.hpp>

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <dqp/board.hpp>
#include <dqp/capacity.hpp>
#include <dqp/hal/can_vehicle_link.hpp>
#include <dqp/hal/clock.hpp>
#include <dqp/hal/key_file.hpp>
#include <dqp/hal/plan_thread.hpp>
#include <dqp/hal/rplidar_sensor.hpp>
#include <dqp/hal/sensor_vehicle_link.hpp>
#include <dqp/hal/serial_port.hpp>
#include <dqp/hal/world_lidar.hpp>
#include <dqp/hal/socketcan_port.hpp>
#include <dqp/node/node_loop.hpp>
#include <dqp/hal/terminal.hpp>
#include <dqp/target/flight_loop.hpp>
#include <dqp/config/node_setup.hpp>
#include <dqp/target/option_parser.hpp>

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
static_assert(sizeof(Reflex) <= board::kBUDGET_BYTES_REFLEX, "budget bytes.reflex: Reflex is over the board's limit");
static_assert(GridMap::kEvidenceBytes <= board::kBUDGET_BYTES_EVIDENCE,
              "budget bytes.evidence: the map's evidence is over the board's limit");
static_assert(sizeof(NodeStorage) <= board::kBUDGET_BYTES_NODE_STORAGE,
              "budget bytes.node_storage: NodeStorage is over the board's limit");

struct NodeOptions {
  NodeSetupOptions setup;
  FixedText<32> can;
  FixedText<256> key;
  bool insecure = false;
  int clock_skew_ms = 100;
  int realtime = 0;  // SCHED_FIFO priority of the node loop; 0: normal. Planning stays background work.
  bool lock_memory = false;
  int cpu = -1, planner_cpu = -1;
  FixedText<256> report;
  FixedText<256> lidar{"bus"};
  double duration_s = 0.0;
  bool exit_when_done = false;
  bool memory = false;
  bool quiet = false;
};
NodeOptions g_options;  // static, like the rest: its text fields are a few hundred bytes

// The node's own LIDAR (--lidar rplidar:DEVICE), static like the rest.
hal::SerialPort g_lidar_port;
hal::RplidarSensor g_rplidar{g_lidar_port, hal::RplidarSettings{}};
// Or the world it ray-casts itself (--lidar sim:WORLD.yaml), in the board
// file's max_world_pixels: dqp-sim's LIDAR (360 beams, 10 m, 10 Hz).
std::uint8_t g_world_bits[(board::kMAX_WORLD_PIXELS + 7) / 8];
hal::RasterWorld g_world{g_world_bits, sizeof g_world_bits};
hal::WorldLidar g_world_lidar{g_world, 360, 10.0, 10.0};

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }


// Every error of the node's start-up: one line on stderr, exit 2.
int refuse(const char* why) {
  hal::print_refusal("dqp-node", why);
  return 2;
}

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
      "\"evidence\": %zu, \"reflex\": %zu, "
      "\"planner_stack\": %zu},\n"
      " \"static_total_bytes\": %zu}\n",
      board.name, kMaxCells, kMaxPath, kMaxEpisodes, kMaxEpisodeTrace, kMaxTree, sizeof(GridMap), sizeof(QPlanner),
      sizeof(AStarPlanner), sizeof(RrtPlanner), sizeof(PsoPlanner), sizeof(PathRefiner), sizeof(Mission),
      sizeof(PlanOutput), sizeof(NodeStorage), sizeof(PlannerSet), GridMap::kEvidenceBytes, sizeof(Reflex),
      sizeof(g_planner_stack),
      sizeof(g_storage) + sizeof(g_planners) + sizeof(g_planner_stack));
}

bool apply_realtime(const NodeOptions& o, hal::PlanThread& planner, char* why, std::size_t n) {
  if (o.lock_memory && ::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    std::snprintf(why, n, "--mlockall: %s (needs root or CAP_IPC_LOCK)", std::strerror(errno));
    return false;
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    if (::sched_setaffinity(0, sizeof set, &set) != 0) {
      std::snprintf(why, n, "--cpu %d: %s", o.cpu, std::strerror(errno));
      return false;
    }
  }
  if (o.planner_cpu >= 0 && !planner.pin_to_cpu(o.planner_cpu)) {
    std::snprintf(why, n, "--planner-cpu %d: the OS refused", o.planner_cpu);
    return false;
  }
  if (o.realtime > 0) {
    // Only this thread: the planner thread was created before, as a normal thread.
    sched_param p{};
    p.sched_priority = o.realtime;
    const int err = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p);
    if (err != 0) {
      std::snprintf(why, n, "--realtime %d: %s (needs root or CAP_SYS_NICE)", o.realtime, std::strerror(err));
      return false;
    }
  }
  return true;
}

// The node's own LIDAR's figures in the report (empty for the bus's scans).
void lidar_figures(const hal::SensorVehicleLink* lidar, bool rplidar, char* out, std::size_t n) {
  out[0] = '\0';
  if (lidar == nullptr) return;
  if (!rplidar) {
    std::snprintf(out, n, ",\n \"world_lidar\": {\"sweeps_taken\": %u, \"bus_scans_dropped\": %u}", lidar->sweeps_delivered(),
                  lidar->bus_scans_dropped());
    return;
  }
  const hal::RplidarCounters c = g_rplidar.counters();
  std::snprintf(out, n,
                ",\n \"rplidar\": {\"sweeps\": %u, \"sweeps_taken\": %u, \"restarts\": %u, \"health_errors\": %u, "
                "\"health_warnings\": %u, \"bad_samples\": %u, \"discarded_bytes\": %u, \"write_failures\": %u, "
                "\"bus_scans_dropped\": %u}",
                c.sweeps, lidar->sweeps_delivered(), c.restarts, c.health_errors, c.health_warnings, c.bad_samples,
                c.discarded_bytes, c.write_failures, lidar->bus_scans_dropped());
}

void write_report(const NodeOptions& o, const BoardInfo& board, const NodeLoop& node, const hal::CanVehicleLink& link,
                  const hal::SocketCanPort& port, const RunFigures& fig, const hal::SensorVehicleLink* lidar, bool rplidar) {
  char lidar_json[512];
  lidar_figures(lidar, rplidar, lidar_json, sizeof lidar_json);
  const Mission& m = node.mission();
  const bool started = node.mission_started();
  const LinkCounters c = link.counters();
  char json[2560];
  std::snprintf(json, sizeof json,
                "{\"board\": \"%s\", \"can\": \"%s\", \"lidar\": \"%s\", \"mode\": \"%s\", \"failure\": \"%s\", \"runtime_s\": %.3f,\n"
                " \"plans\": %d, \"replans\": %d, \"plan_ms\": {\"min\": %.3f, \"mean\": %.3f, \"max\": %.3f},\n"
                " \"deadline_overruns\": %d, \"failsafe_holds\": %d, \"scans\": %u, \"setpoints\": %u,\n"
                " \"largest_setpoint_interval_ms\": %.3f, \"largest_loop_step_ms\": %.3f, \"largest_loop_step_cpu_ms\": %.3f,\n"
                " \"rejected_frames\": %u, \"dropped_scans\": %u, \"partial_scans\": %u, \"lost_frames\": %u, \"send_failures\": %u,\n"
                " \"authenticated\": %s, \"unauthentic_frames\": %u, \"stale_frames\": %u,\n"
                " \"bus\": {\"state\": \"%s\", \"tx_frames\": %llu, \"rx_frames\": %llu, \"error_frames\": %llu, \"bus_off\": %llu}%s}\n",
                board.name, o.can.c_str(), o.lidar.c_str(), protocol::to_string(node.mode()), node.failure_reason(), fig.runtime_s,
                started ? m.plans() : 0, started ? m.replans() : 0, started ? m.plan_ms_min() : 0.0,
                started ? m.plan_ms_mean() : 0.0, started ? m.plan_ms_max() : 0.0, started ? m.deadline_overruns() : 0,
                fig.failsafe_holds >= 0 ? fig.failsafe_holds : node.failsafe_entries(), node.scans_taken(),
                node.setpoints_sent(), fig.largest_setpoint_interval_s * 1e3,
                fig.largest_step_s * 1e3, fig.largest_step_cpu_s * 1e3, c.rejected_frames, c.dropped_scans, c.partial_scans, c.lost_frames, link.send_failures(),
                o.key.empty() ? "false" : "true", c.unauthentic_frames, c.stale_frames,
                hal::to_string(port.state()), static_cast<unsigned long long>(port.stats().tx_frames),
                static_cast<unsigned long long>(port.stats().rx_frames),
                static_cast<unsigned long long>(port.stats().error_frames),
                static_cast<unsigned long long>(port.stats().bus_off), lidar_json);
  if (!o.quiet) std::fputs(json, stderr);
  if (o.report.empty()) return;
  std::FILE* f = std::fopen(o.report.c_str(), "w");
  const bool written = f != nullptr && std::fputs(json, f) >= 0;
  if (f == nullptr || std::fclose(f) != 0 || !written)
    std::fprintf(stderr, "dqp-node: cannot write the report %s: %s\n", o.report.c_str(), std::strerror(errno));
}

// --lidar: "bus" (the vehicle sends the scans), "rplidar:DEVICE[@BAUD]"
// (the node reads its own RPLIDAR; 115200 bit/s unless given) or
// "sim:WORLD.yaml" (it ray-casts that ROS map). Opens the device and starts
// an A1's motor (DTR low; a pseudo-terminal has no DTR), or loads the world.
// `own`: the node's own sensor, or null for the bus's scans.
bool open_lidar(const char* choice, hal::SweepSource*& own, char* why, int why_size) {
  own = nullptr;
  if (std::strcmp(choice, "bus") == 0) return true;
  constexpr const char kSim[] = "sim:";
  if (std::strncmp(choice, kSim, sizeof kSim - 1) == 0) {
    char world_why[280];
    if (!g_world.load_ros_map(choice + sizeof kSim - 1, world_why, sizeof world_why)) {
      std::snprintf(why, static_cast<std::size_t>(why_size), "--lidar sim: %s", world_why);
      return false;
    }
    own = &g_world_lidar;
    return true;
  }
  constexpr const char kRplidar[] = "rplidar:";
  if (std::strncmp(choice, kRplidar, sizeof kRplidar - 1) != 0) {
    std::snprintf(why, static_cast<std::size_t>(why_size), "--lidar %s: bus, rplidar:DEVICE[@BAUD] or sim:WORLD.yaml", choice);
    return false;
  }
  char device[256];
  std::snprintf(device, sizeof device, "%s", choice + sizeof kRplidar - 1);
  int baud = 115200;
  if (char* at = std::strrchr(device, '@')) {
    char* end = nullptr;
    baud = static_cast<int>(std::strtol(at + 1, &end, 10));
    if (end == at + 1 || *end != '\0') {
      std::snprintf(why, static_cast<std::size_t>(why_size), "--lidar %s: '%s' is not a bit rate", choice, at + 1);
      return false;
    }
    *at = '\0';
  }
  if (device[0] == '\0') {
    std::snprintf(why, static_cast<std::size_t>(why_size), "--lidar rplidar: needs the device, e.g. rplidar:/dev/ttyUSB0");
    return false;
  }
  char port_why[300];
  if (!g_lidar_port.open(device, baud, port_why, sizeof port_why)) {
    std::snprintf(why, static_cast<std::size_t>(why_size), "--lidar: %s", port_why);
    return false;
  }
  (void)g_lidar_port.set_dtr(false);
  own = &g_rplidar;
  return true;
}

double node_time_now(const void* origin_us) {
  return static_cast<double>(hal::utc_now_us() - *static_cast<const std::int64_t*>(origin_us)) * 1e-6;
}

int fly(const BoardInfo& board, const NodeOptions& o) {
  char why[320];
  NodeParams params;
  Planner* planner = nullptr;
  if (!prepare(o.setup, g_storage, g_planners, planner, params, why, sizeof why)) return refuse(why);
  // The key before the bus: a node that cannot authenticate never joins it.
  if (o.key.empty() && !o.insecure)
    return refuse("no --key: the node takes commands only from who holds the bus key (dqp-can keygen writes one); "
                  "--insecure flies without");
  if (!o.key.empty() && o.insecure) return refuse("--key and --insecure: give one");
  protocol::BusKey key;
  if (!o.key.empty() && !hal::read_key_file(o.key.c_str(), "--key", key, why, sizeof why)) return refuse(why);

  hal::SweepSource* own_lidar = nullptr;
  if (!open_lidar(o.lidar.c_str(), own_lidar, why, sizeof why)) return refuse(why);

  hal::SocketCanPort port;
  char port_why[256];
  if (!port.open(o.can.c_str(), port_why, sizeof port_why)) {
    std::snprintf(why, sizeof why, "--can: %s", port_why);
    return refuse(why);
  }
  hal::PlanThread planner_thread;
  int error = 0;
  if (!planner_thread.launch(g_planner_stack, error)) {
    const long least = ::sysconf(_SC_THREAD_STACK_MIN);
    if (error == EINVAL && least > 0 && sizeof g_planner_stack < static_cast<std::size_t>(least))
      std::snprintf(why, sizeof why, "cannot start the planner thread: its stack (planner_stack_kb %lld of the board file) is below "
                    "this system's minimum of %ld KB", static_cast<long long>(board::kPLANNER_STACK_KB), least / 1024);
    else
      std::snprintf(why, sizeof why, "cannot start the planner thread: %s", std::strerror(error));
    return refuse(why);
  }
  if (!apply_realtime(o, planner_thread, why, sizeof why)) return refuse(why);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);

  hal::SteadyClock clock;
  hal::CanVehicleLink link(port);
  // Frames sent before the node's clock origin (the whole second it started
  // in) less the skew are refused: a replay of the log verifies the same.
  const std::int64_t origin_us = hal::utc_now_us() / 1'000'000 * 1'000'000;
  protocol::FrameSealer sealer(key, protocol::Direction::kNodeToVehicle);
  protocol::FrameVerifier verifier(key, protocol::Direction::kVehicleToNode, origin_us, o.clock_skew_ms * 1000LL);
  if (!o.key.empty()) link.set_authentication(sealer, verifier);
  NodeLoop node;
  node.configure(g_storage, *planner, g_planners.refiner, planner_thread, &clock, params);
  if (!o.quiet)
    std::fprintf(stderr, "dqp-node (%s): planning on %s, %s at %g m, %dx%d cells\n", board.name, o.can.c_str(),
                 planner->name(), o.setup.planner.resolution, g_storage.map.geometry().nx, g_storage.map.geometry().ny);

  link.set_time_origin_us(origin_us);
  node.set_clock_origin(static_cast<std::uint32_t>(origin_us / 1'000'000));
  FlightLimits limits;
  limits.duration_s = o.duration_s;
  limits.exit_when_done = o.exit_when_done;
  hal::SensorVehicleLink lidar_link(link, own_lidar != nullptr ? *own_lidar : g_world_lidar, node_time_now, &origin_us);
  hal::PumpedLink& inputs = own_lidar != nullptr ? static_cast<hal::PumpedLink&>(lidar_link) : link;
  const RunFigures fig = run_flight_loop(node, inputs, clock, origin_us, g_stop, limits);
  write_report(o, board, node, link, port, fig, own_lidar != nullptr ? &lidar_link : nullptr, own_lidar == &g_rplidar);
  return node.mode() == protocol::NodeMode::kFailed ? 1 : 0;
}

}  // namespace

int run(const BoardInfo& board, int argc, char** argv) {
  NodeOptions& o = g_options;
  // On the vehicle every plan has a deadline (the board file's): a plan cut
  // by it flies its best path so far, or holds.
  o.setup.flight.plan_deadline_ms = static_cast<double>(board::kPLAN_DEADLINE_MS);
  OptionParser cmd;
  cmd.text("--can", o.can, "SocketCAN interface of the vehicle bus (CAN FD, mtu 72), e.g. can0 or vcan0");
  cmd.text("--key", o.key, "bus key file (64 hex digits, mode 600; dqp-can keygen): seal what the node sends, take only "
           "authentic, fresh frames");
  cmd.flag("--insecure", o.insecure, "fly without a key: CRC-only frames, taken from anyone on the bus (bench use only)");
  cmd.integer("--clock-skew-ms", o.clock_skew_ms,
              "--key: how far apart the node's and the vehicle's UTC clocks may be; frames from further ahead, or "
              "sent more than this before the node started, are refused", Range::closed(1, 60000));
  declare_node_setup_options(cmd, o.setup);
  cmd.integer("--realtime", o.realtime,
              "SCHED_FIFO priority of the node loop, 1-99 (the planner thread stays a normal thread); 0: off",
              Range::closed(0, 99));
  cmd.flag("--mlockall", o.lock_memory, "lock all memory (no page faults in flight)");
  cmd.integer("--cpu", o.cpu, "pin the node loop to this CPU (-1: no pinning)", Range::closed(-1, CPU_SETSIZE - 1));
  cmd.integer("--planner-cpu", o.planner_cpu, "pin the planner thread to this CPU (-1: no pinning)",
              Range::closed(-1, CPU_SETSIZE - 1));
  cmd.text("--lidar", o.lidar, "where the scans come from: bus (the vehicle sends them, default); rplidar:DEVICE[@BAUD] "
           "(the node's own SLAMTEC RPLIDAR A-series on a serial port, 115200 bit/s unless given, at the vehicle's "
           "centre facing its front); or sim:WORLD.yaml (the node ray-casts that ROS map from the vehicle state it "
           "receives: 360 beams, 10 m, 10 Hz; dqp-sim fly --truth-map writes one). With its own, scans on the bus are "
           "dropped");
  cmd.text("--report", o.report, "write the run's figures (JSON) here at exit");
  cmd.number("--duration", o.duration_s, "exit after this many seconds (0: run until SIGINT/SIGTERM)",
             Range::closed(0, 1e7));
  cmd.flag("--exit-when-done", o.exit_when_done, "exit a second after the mission is reached or has failed");
  cmd.flag("--memory", o.memory, "print the static storage of the planner (JSON, bytes) and exit");
  cmd.flag("--quiet", o.quiet, "no start-up line and no report on stderr");
  char why[320];
  switch (cmd.parse(argc, argv, why, sizeof why)) {
    case OptionParser::Result::kHelp: {
      char intro[512];
      std::snprintf(intro, sizeof intro,
                    "dqp-node (%s: %s): the onboard Dynamic Q-planning planner. Takes vehicle state, LIDAR scans and "
                    "mission commands from a CAN FD bus, sends setpoints, status and heartbeat (docs/can-protocol.md). "
                    "A flight's bus log replays with dqp-replay.\n\nusage: dqp-node --can IFACE --area X0,Y0,X1,Y1 "
                    "[OPTIONS]",
                    board.name, board.description);
      cmd.print_help(stdout, intro);
      return hal::finish_stdout("dqp-node");
    }
    case OptionParser::Result::kError:
      hal::print_refusal("dqp-node", why, " (try --help)");
      return 2;
    case OptionParser::Result::kOk: break;
  }
  if (o.memory) {
    print_memory(board);
    return hal::finish_stdout("dqp-node");
  }
  if (o.can.empty()) return refuse("--can IFACE is required (try --help)");
  return fly(board, o);
}

}  // namespace dqp::node
