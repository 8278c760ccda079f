// dqp-node and dqp-can as a user meets them: help, one-line reasons for bad
// input, and (for dqp-node) a refusal that names what is missing on a host
// whose kernel has no CAN or no such interface.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <dqp/host/candump.hpp>
#include <dqp/protocol/messages.hpp>

#include "hostile.hpp"

namespace dqp::sim {

using test::count_lines;
using test::expect_one_line_refusal;
using test::run;

namespace {

const std::string kNode = DQP_NODE_BINARY;

}  // namespace

TEST(NodeCli, HelpNamesTheBusAndBoardOptions) {
  const auto r = run(kNode + " --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* option : {"--can", "--area", "--planner", "--resolution", "--plan-deadline-ms", "--input-timeout-ms",
                             "--realtime", "--mlockall", "--cpu", "--report", "--memory"})
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
}

TEST(NodeCli, BadInputGetsOneLine) {
  expect_one_line_refusal(kNode + " --area 0,0,30,30", "--can IFACE is required");
  expect_one_line_refusal(kNode + " --can vcan0", "--area");
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,-3,30", "XMAX > XMIN");
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,1000,1000 --resolution 0.1", "over this board's capacity");
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,30,30 --planner nope", "unknown planner");
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,30,30 --speed 50", "--speed");
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,30,30 --frobnicate", "frobnicate");
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,30,30 --cpu 100000", "--cpu '100000': out of range -1..1023");
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,30,30 --input-timeout-ms nan", "--input-timeout-ms");
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,30,30 --speed 1 --speed=2", "--speed given twice");
  // -1 means the mode's margin; other negative margins are refused by both parsers.
  expect_one_line_refusal(kNode + " --can vcan0 --area 0,0,30,30 --margin -0.5", "out of range -1 or [0, 5]");
  expect_one_line_refusal(kSim + " fly --world indoor --margin -0.5", "out of range -1 or [0, 5]");
  // No such interface, or (this machine) no CAN in the kernel at all: either
  // way one line that says which, before anything is planned.
  const auto r = run(kNode + " --can dqpnone0 --area 0,0,30,30 --insecure");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_TRUE(r.err.find("no CAN interface 'dqpnone0'") != std::string::npos ||
              r.err.find("this kernel has no CAN support") != std::string::npos)
      << r.err;
}

TEST(NodeCli, MemoryListsEveryPlannerAndTheMission) {
  const auto r = run(kNode + " --memory");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // The names the board files budget them under (budget.bytes.<name>).
  for (const char* k : {"grid_map", "mission", "q_planner", "astar", "rrt", "pso", "refiner", "node_storage", "planner_stack"})
    EXPECT_GT(j.at("bytes").at(k).get<long>(), 0) << k;
  EXPECT_GT(j.at("static_total_bytes").get<long>(), j["bytes"]["node_storage"].get<long>());
  EXPECT_GE(j.at("capacities").at("max_cells").get<long>(), 40000);  // 100 x 100 m at 0.5 m
}

TEST(NodeCli, TheSimulatorPrintsTheNodeOptionsOfAFlight) {
  const auto r = run(kSim + " fly --world outdoor --resolution 0.25 --seed 7 --speed 3 --node-args");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* part : {"--area ", "--resolution 0.25", "--seed 7", "--speed 3", "--planner dynamic-q"})
    EXPECT_NE(r.out.find(part), std::string::npos) << part << " in " << r.out;
  // And the node takes them (it stops at the bus, which this test has none of).
  const auto n = run(kNode + " --can dqpnone0 --insecure " + r.out.substr(0, r.out.find('\n')));
  EXPECT_EQ(n.exit_code, 2);
  EXPECT_NE(n.err.find("--can:"), std::string::npos) << n.err;
}

TEST(CanCli, DecodesALogToJsonLinesAndNamesWhatItCannot) {
  const auto dir = test::temp_dir("can");
  const auto ex = run(kCan + " example-log");
  ASSERT_EQ(ex.exit_code, 0) << ex.err;
  test::write_file(dir / "bus.log", ex.out + "(2.0) vcan0 555#0102\n(2.1) vcan0 100##1AA\nnot a frame\n");
  const auto r = run(kCan + " decode " + (dir / "bus.log").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  int decoded = 0, unknown = 0, malformed = 0, unparsed = 0;
  while (std::getline(lines, line)) {
    const auto j = nlohmann::json::parse(line);
    if (j.contains("signals")) ++decoded;
    else if (j.value("error", "") == "unknown id") ++unknown;
    else if (j.contains("name")) ++malformed;
    else ++unparsed;
  }
  EXPECT_EQ(decoded, count_lines(ex.out));
  EXPECT_EQ(unknown, 1);
  EXPECT_EQ(malformed, 1);  // a SETPOINT of one byte
  EXPECT_EQ(unparsed, 1);
  const auto missing = run(kCan + " decode " + (dir / "nope.log").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(count_lines(missing.err), 1);
}

// Keys (docs/can-protocol.md, "Keys"): checked before the bus is opened, so
// these refusals come on a machine without CAN too, each in one line.
TEST(KeyFiles, AreCheckedBeforeTheBusAndRefusedWithOneLine) {
  const auto dir = test::temp_dir("keys");
  const std::string key = (dir / "bus.key").string();
  const auto made = run(kCan + " keygen " + key);
  ASSERT_EQ(made.exit_code, 0) << made.err;
  EXPECT_EQ(std::filesystem::status(key).permissions() & std::filesystem::perms::all,
            std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  expect_one_line_refusal(kCan + " keygen " + key, "a key is never overwritten");
  test::write_file(dir / "short.key", std::string(62, 'a') + "\n");
  test::write_file(dir / "open.key", std::string(64, 'b') + "\n");
  test::write_file(dir / "text.key", std::string(63, 'c') + "g\n");
  std::filesystem::permissions(dir / "short.key", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  std::filesystem::permissions(dir / "text.key", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  std::filesystem::permissions(dir / "open.key", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write |
                                                     std::filesystem::perms::group_read);
  const std::string node = kNode + " --can dqpnone0 --area 0,0,30,30 ";
  const std::string vehicle = kSim + " fly --world indoor --bus dqpnone0 ";
  for (const std::string& end : {node, vehicle}) {
    expect_one_line_refusal(end, "no --key");
    expect_one_line_refusal(end + "--key " + (dir / "none.key").string(), "No such file");
    expect_one_line_refusal(end + "--key " + (dir / "short.key").string(), "not a bus key (63 bytes");
    expect_one_line_refusal(end + "--key " + (dir / "text.key").string(), "not a bus key");
    expect_one_line_refusal(end + "--key " + (dir / "open.key").string(), "readable or writable by group or others (mode 640)");
    expect_one_line_refusal(end + "--key " + key + " --insecure", "--key and --insecure: give one");
    // A good key passes: the refusal is the bus's now.
    const auto r = run(end + "--key " + key);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err.find("--key"), std::string::npos) << r.err;
  }
  expect_one_line_refusal(kSim + " fly --world indoor --bus dqpnone0 --insecure --bus-attack 5", "needs --key");
  // NaN passes CLI11's own range check: the options are held to theirs.
  expect_one_line_refusal(kSim + " fly --world indoor --bus dqpnone0 --key " + key + " --bus-attack nan", "--bus-attack: nan");
  expect_one_line_refusal(kSim + " fly --world indoor --bus dqpnone0 --key " + key + " --clock-skew-ms nan", "--clock-skew-ms: nan");
  expect_one_line_refusal(kReplay + " --replay " + key + " --clock-skew-ms nan --area 0,0,30,30", "--clock-skew-ms: nan");
}

TEST(KeyFiles, DecodeWithTheKeyMarksEachFrame) {
  const auto dir = test::temp_dir("keydecode");
  const std::string key = (dir / "bus.key").string();
  ASSERT_EQ(run(kCan + " keygen " + key).exit_code, 0);
  // The example log's frames are unsigned: with a key each authenticated one is refused.
  const auto ex = run(kCan + " example-log");
  test::write_file(dir / "bus.log", ex.out);
  const auto r = run(kCan + " decode --key " + key + " " + (dir / "bus.log").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  int forged = 0, unchecked = 0;
  while (std::getline(lines, line)) {
    const auto j = nlohmann::json::parse(line);
    const std::string auth = j.value("auth", "");
    if (auth.rfind("forged", 0) == 0 || auth.rfind("segment", 0) == 0) ++forged;
    else if (auth.rfind("not authenticated", 0) == 0) ++unchecked;
  }
  EXPECT_EQ(unchecked, 3);  // the status at its three range points
  EXPECT_EQ(forged, count_lines(ex.out) - 3);
  EXPECT_NE(r.err.find("refused by authentication"), std::string::npos) << r.err;
}

TEST(CanCli, StatsCountsFramesAndTheSetpointGap) {
  const auto dir = test::temp_dir("canstats");
  std::string log;
  for (int i = 0; i < 10; ++i) {
    char line[96];
    // Setpoints every 20 ms, one of them 45 ms late.
    std::snprintf(line, sizeof line, "(%.6f) vcan0 100##1%048d\n", 1.0 + 0.02 * i + (i >= 5 ? 0.025 : 0.0), 0);
    log += line;
  }
  test::write_file(dir / "bus.log", log);
  const auto r = run(kCan + " stats " + (dir / "bus.log").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["setpoints"].get<int>(), 10);
  EXPECT_NEAR(j["largest_setpoint_gap_ms"].get<double>(), 45.0, 0.01);
  EXPECT_EQ(j["messages"]["SETPOINT"]["frames"].get<int>(), 10);
  EXPECT_GT(j["bus_load_percent"].get<double>(), 0.0);
}

}  // namespace dqp::sim

namespace dqp::sim {
namespace {

// Replay and its picture refuse what they cannot use with one line.
TEST(ReplayCli, BadLogsAreRefusedWithOneLine) {
  const auto dir = test::temp_dir("replay");
  test::write_file(dir / "junk.log", "this is not a candump log\n");
  test::write_file(dir / "empty-bus.log", "(1.000000) vcan0 7FF##100\n");
  test::write_file(dir / "broken-time.log", "(1.000000) vcan0 7FF##100\n(200000.000000) vcan0 7FF##100\n");
  const std::string area = " --area 0,0,30,30";
  expect_one_line_refusal(kReplay + " --replay " + (dir / "nope.log").string() + area, "cannot open file");
  expect_one_line_refusal(kReplay + " --replay " + (dir / "junk.log").string() + area, "candump");
  expect_one_line_refusal(kReplay + " --replay " + (dir / "junk.log").string(), "--area");
  expect_one_line_refusal(kReplay + " --replay " + (dir / "junk.log").string() + area + " --can vcan0", "without a bus");
  expect_one_line_refusal(kSim + " draw-log --log " + (dir / "junk.log").string() + " --svg " + (dir / "a.svg").string(),
                                "candump");
  expect_one_line_refusal(kSim + " draw-log --log " + (dir / "empty-bus.log").string() + " --svg " + (dir / "a.svg").string(),
                                "VEHICLE_STATE");
}

// A log of the node's own inputs, made here: the replay of it must equal it.
// (The HIL test replays a real flight; this one needs no bus.)
TEST(ReplayCli, AReplayOfAReplayIsTheSame) {
  const auto dir = test::temp_dir("replay2");
  // The vehicle's states with the node's answer to them (its --replay-out):
  // identical on a second replay.
  whole_flight_log(dir);
  const auto second = run(kReplay + " --replay " + (dir / "whole.log").string() + kArea + " --report " +
                          (dir / "r.json").string() + " --quiet");
  std::ifstream r(dir / "r.json");
  const auto j = nlohmann::json::parse(r);
  EXPECT_EQ(second.exit_code, 0) << j.dump();
  EXPECT_GT(j["setpoints"]["identical"].get<int>(), 40);
  EXPECT_EQ(j["setpoints"]["different"].get<int>(), 0);
}

}  // namespace
}  // namespace dqp::sim

namespace dqp::sim {
namespace {

// The bus fault options take a share in [0, 0.5]; NaN is not one (CLI11's own
// range check lets it through), and without a bus they are refused.
TEST(FaultOptions, OutOfRangeOrWithoutABusAreRefused) {
  expect_one_line_refusal(kSim + " fly --bus-drop nan --node-args", "--bus-drop: nan is out of range [0, 0.5]");
  expect_one_line_refusal(kSim + " fly --bus-corrupt nan --max-time 1", "--bus-corrupt: nan is out of range [0, 0.5]");
  expect_one_line_refusal(kSim + " fly --bus-drop 0.6 --node-args", "--bus-drop");
  expect_one_line_refusal(kSim + " fly --bus-flood 8,2 --max-time 1", "need --bus IFACE");
}

// Found by fuzz_candump: a line whose interface name held NUL bytes parsed,
// and formatted back to a line that did not. Interface names are 1..15
// printable bytes, as Linux's.
TEST(Candump, InterfaceNamesArePrintableAndShort) {
  host::CandumpLine line;
  const char* why = "";
  using namespace std::string_literals;
  const std::string nul = "(1734280000.123456) \t\0\0\0 123#0102"s;
  ASSERT_EQ(nul.size(), 33u);
  EXPECT_FALSE(host::parse_candump_line(nul, line, why));
  EXPECT_NE(std::string(why).find("interface"), std::string::npos) << why;
  EXPECT_FALSE(host::parse_candump_line("(1.000000) averyveryverylongname 123#01", line, why));
  EXPECT_TRUE(host::parse_candump_line("(1.000000) vcan0 123#01", line, why)) << why;
  EXPECT_EQ(line.interface, "vcan0");
}

}  // namespace
}  // namespace dqp::sim
