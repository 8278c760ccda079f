// The hostile-input contract, second round: the tools that came last
// (dqp-replay, dqp-can, bench --merge, the outputs of every command). Each
// test pins one class of failure found, and fails without its fix: a
// comparison reported as made when it was not, readers unbounded in memory
// or time, results that lose or overwrite a file, a limit the flight did not
// keep.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <nlohmann/json.hpp>

#include <dqp/host/candump.hpp>
#include <dqp/protocol/messages.hpp>
#include "hostile.hpp"

namespace dqp::sim {

namespace {


std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

nlohmann::json replay_report(const std::filesystem::path& log, const std::filesystem::path& dir, int& exit_code) {
  const auto report = dir / "r.json";
  std::filesystem::remove(report);
  const Outcome o = run_bounded("--replay " + log.string() + kArea + " --report " + report.string() + " --quiet", kReplay);
  expect_contract(o, log.string());
  exit_code = o.r.exit_code;
  return std::filesystem::exists(report) ? nlohmann::json::parse(test::read_file(report)) : nlohmann::json();
}

bool is_frame(const std::string& line, std::uint32_t id) {
  host::CandumpLine l;
  const char* why = "";
  return host::parse_candump_line(line, l, why) && l.frame.id == id;
}

}  // namespace

// Class 1: a replay's verdict compares every recorded setpoint; one it did
// not replay is a difference, and a log with none compares nothing.
TEST(HostileInput, ReplayExitsZeroOnlyWhenEveryRecordedSetpointWasReplayedAndEqual) {
  const auto dir = test::temp_dir("hostile-replay-verdict");
  const auto whole = lines_of(whole_flight_log(dir));
  int code = -1;
  const auto baseline = replay_report(dir / "whole.log", dir, code);
  ASSERT_EQ(code, 0) << baseline.dump();
  ASSERT_GT(baseline["setpoints"]["recorded"].get<int>(), 40);

  // Duplicated lines: every recorded setpoint twice, the replay sends each once.
  std::vector<std::string> doubled;
  for (const std::string& l : whole) {
    doubled.push_back(l);
    if (is_frame(l, protocol::kSetpointId)) doubled.push_back(l);
  }
  test::write_file(dir / "doubled.log", joined(doubled));
  auto j = replay_report(dir / "doubled.log", dir, code);
  EXPECT_EQ(code, 1) << j.dump();
  EXPECT_EQ(j["setpoints"]["missing"].get<int>(), baseline["setpoints"]["recorded"].get<int>()) << j.dump();

  // Vehicle frames whose CRC is broken: the node hears none of them.
  std::vector<std::string> bad_crc;
  for (std::string l : whole) {
    if (is_frame(l, protocol::kVehicleStateId)) l.back() = l.back() == '0' ? '1' : '0';
    bad_crc.push_back(l);
  }
  test::write_file(dir / "bad-crc.log", joined(bad_crc));
  j = replay_report(dir / "bad-crc.log", dir, code);
  EXPECT_NE(code, 0) << j.dump();

  // A first line from far in the future: every later input waits behind it.
  CanFrame late;
  ASSERT_EQ(protocol::encode(protocol::VehicleState{0.0, Vec3(3, 4, 1), Vec3::Zero(), 0.5}, late), Status::kOk);
  late.timestamp_us = 1'700'000'000'000'000 + 3'000'000'000;  // 50 minutes on
  char line[160];
  ASSERT_GT(host::format_candump_line(late, "vcan0", line, sizeof line), 0u);
  test::write_file(dir / "late-first.log", std::string(line) + "\n" + joined(whole));
  j = replay_report(dir / "late-first.log", dir, code);
  EXPECT_NE(code, 0) << j.dump();

  // The vehicle's frames alone: nothing to compare with, never "identical".
  j = replay_report(dir / "vehicle.log", dir, code);
  EXPECT_EQ(code, 1) << j.dump();
  EXPECT_NE(j["verdict"].get<std::string>().find("nothing was compared"), std::string::npos) << j.dump();
}

// Class 1 (a heartbeat claiming a far-off time) and class 2 (a short log
// spanning almost a day): refused at once, not stepped through.
TEST(HostileInput, ReplayRefusesTimeLinesItCannotFollow) {
  const auto dir = test::temp_dir("hostile-replay-time");
  const auto whole = lines_of(whole_flight_log(dir));
  std::vector<std::string> far;
  bool changed = false;
  for (std::string l : whole) {
    host::CandumpLine parsed;
    const char* why = "";
    protocol::Heartbeat hb;
    if (!changed && host::parse_candump_line(l, parsed, why) && protocol::decode(parsed.frame, hb) == Status::kOk &&
        parsed.frame.id == protocol::kHeartbeatId) {
      hb.time_s += 40000.0;
      CanFrame f;
      ASSERT_EQ(protocol::encode(hb, f), Status::kOk);
      f.timestamp_us = parsed.frame.timestamp_us;
      char line[160];
      ASSERT_GT(host::format_candump_line(f, "vcan0", line, sizeof line), 0u);
      l = line;
      changed = true;
    }
    far.push_back(l);
  }
  ASSERT_TRUE(changed);
  test::write_file(dir / "far-heartbeat.log", joined(far));
  expect_refused("--replay " + (dir / "far-heartbeat.log").string() + kArea, "first heartbeat says", kReplay);

  // Four lines, almost a day apart: the node's first frames and one more a day later.
  std::vector<std::string> day;
  int node_frames = 0;
  std::string last_setpoint;
  for (const std::string& l : whole) {
    if (is_frame(l, protocol::kSetpointId)) last_setpoint = l;
    if (day.size() < 3 && (is_frame(l, protocol::kVehicleStateId) || is_frame(l, protocol::kHeartbeatId)))
      day.push_back(l), node_frames += is_frame(l, protocol::kHeartbeatId);
  }
  host::CandumpLine sp;
  const char* why = "";
  ASSERT_TRUE(host::parse_candump_line(last_setpoint, sp, why));
  sp.frame.timestamp_us += 86000LL * 1'000'000;
  char line[160];
  ASSERT_GT(host::format_candump_line(sp.frame, "vcan0", line, sizeof line), 0u);
  day.push_back(line);
  test::write_file(dir / "day.log", joined(day));
  expect_refused("--replay " + (dir / "day.log").string() + kArea, "the node sent nothing from", kReplay);
}

// Classes 7 and 9: every output is checked before the work, against the
// inputs and the other outputs; nothing is printed before the refusal.
TEST(HostileInput, OutputsAreCheckedBeforeTheWorkAndNeverOverwriteAnInput) {
  const auto dir = test::temp_dir("hostile-outputs");
  whole_flight_log(dir);
  const std::string log = (dir / "whole.log").string();
  const std::string before = test::read_file(log);
  expect_refused("--replay " + log + kArea + " --replay-out " + log, "is also an input of this run", kReplay);
  EXPECT_EQ(test::read_file(log), before);
  expect_refused("--replay " + log + kArea + " --replay-out " + (dir / "same").string() + " --report " + (dir / "same").string(),
                 "each output needs its own file", kReplay);
  expect_refused("--replay " + log + kArea + " --report /missing/dir/r.json", "/missing/dir does not exist", kReplay);
  // The simulator's commands too, and a refused run creates no file.
  const auto absent = dir / "absent.json";
  expect_refused("bench --quiet --mode nonsense --json " + absent.string(), "--mode must be plan or fly");
  EXPECT_FALSE(std::filesystem::exists(absent));
  expect_refused("plan --world indoor --report " + (dir / "r.json").string() + " --svg " + (dir / "r.json").string(),
                 "each output needs its own file");
  expect_refused("draw-log --log " + log + " --svg " + log, "is also an input of this run");
  EXPECT_EQ(test::read_file(log), before);
}

// Class 3: standard input is read in bounded memory, up to the size limit.
TEST(HostileInput, CanReadsStandardInputInBoundedMemory) {
  for (const char* command : {"decode -", "stats -"}) {
    // An endless line with no newline: refused at the size limit, never held.
    const std::string bound = kSanitized ? "" : "prlimit --as=300000000 ";
    const std::string cmd = "bash -c \"yes a | tr -d '\\n' | " + bound + "timeout 60 " + kCan + " " + command + "\"";
    const auto r = test::run(cmd);
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.err;
    EXPECT_NE(r.err.find("the limit for a bus log"), std::string::npos) << command << "\n" << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
  }
}

// Class 6: stats measures rates only over a time line that goes forward.
TEST(HostileInput, CanStatsRefusesLogsWithoutADuration) {
  const auto dir = test::temp_dir("hostile-can-stats");
  const std::string a = "(2.000000) vcan0 100##1" + std::string(96, '0') + "\n";
  const std::string b = "(1.000000) vcan0 100##1" + std::string(96, '0') + "\n";
  const std::map<std::string, std::pair<std::string, std::string>> cases = {
      {"decreasing", {a + b, "is before the previous frame's"}},
      {"equal", {a + a, "stats needs frames at two times"}},
      {"one", {a, "stats needs frames at two times"}},
      {"garbage", {"garbage\nmore garbage\n", "is a candump line"}},
      {"empty", {"", "empty"}}};
  for (const auto& [name, c] : cases) {
    test::write_file(dir / (name + ".log"), c.first);
    expect_refused("stats " + (dir / (name + ".log")).string(), c.second, kCan);
  }
  test::write_file(dir / "garbage.log", "garbage\n");
  expect_refused("decode " + (dir / "garbage.log").string(), "is a candump line", kCan);
}

// Classes 4 and 5: a merge holds its shards to a size it can parse, and
// refuses shards of different campaigns.
TEST(HostileInput, BenchMergeRefusesHugeShardsAndOtherCampaigns) {
  const auto dir = test::temp_dir("hostile-merge");
  // A valid bench result of some 240 MB (within the old 1 GiB limit): parsing
  // it took more memory than the bound (bad_alloc, exit 3); now it is refused
  // by its size before it is read.
  {
    std::ofstream big(dir / "big.json");
    big << R"({"schema": "dqp-bench/2", "config": {}, "planners": [{"planner": "astar", "mode": "plan", "world": "indoor", "runs": [)";
    std::string rewards = "1";
    for (int k = 0; k < 600; ++k) rewards += ",1";
    for (int i = 0; i < 200000; ++i)
      big << (i ? "," : "") << "{\"seed\": " << i + 1 << R"(, "exit_code": 0, "plan_ms": 1.0, "rewards": [)" << rewards << "]}";
    big << "]}]}";
  }
  EXPECT_GT(std::filesystem::file_size(dir / "big.json"), 200u << 20);
  expect_refused("bench --merge " + (dir / "big.json").string(), "over the limit");
  std::filesystem::remove(dir / "big.json");
  // Two shards of campaigns at different resolutions.
  for (const char* res : {"1", "0.5"}) {
    const std::string out = (dir / (std::string("s") + res + ".json")).string();
    ASSERT_EQ(test::run(kSim + " bench --quiet --world indoor --planners astar --reps 2 --shard " +
                        (std::string(res) == "1" ? "1/2" : "2/2") + " --resolution " + res + " --json " + out)
                  .exit_code,
              0);
  }
  expect_refused("bench --merge " + (dir / "s1.json").string() + " " + (dir / "s0.5.json").string(), "ran with --resolution");
}

// Class 8: --speed is a limit the flight keeps: the flight controller holds
// its velocity command to it (without, the pull toward the setpoint's point
// ahead flew 0.82 m/s at --speed 0.5).
TEST(HostileInput, TheFlightKeepsItsSpeedOption) {
  const auto dir = test::temp_dir("hostile-speed");
  const auto report = dir / "fly.json", trace = dir / "trace.csv";
  const auto r = test::run(kSim + " fly --world indoor --quiet --speed 0.5 --report " + report.string() + " --trace " + trace.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The trace's horizontal speeds (t,x,y,z,vx,vy,vz,yaw per row).
  double peak = 0.0;
  std::istringstream rows(test::read_file(trace));
  std::string row;
  std::getline(rows, row);  // header
  while (std::getline(rows, row)) {
    double v[8];
    ASSERT_EQ(std::sscanf(row.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7]), 8);
    peak = std::max(peak, std::hypot(v[4], v[5]));
  }
  // The vehicle's own tracking in sharp turns overshoots by a little, never by the pull.
  EXPECT_LE(peak, 0.7);
  EXPECT_GE(peak, 0.45) << "it flew at its speed";
  EXPECT_NEAR(nlohmann::json::parse(test::read_file(report))["peak_speed_mps"].get<double>(), peak, 1e-3);
}

// bench --json has one layout whatever the planner count, and says what made it.
TEST(Bench, JsonHasOneSchemaWithTheCommandLineTheCommitAndTheMachine) {
  const auto dir = test::temp_dir("bench-schema");
  std::vector<nlohmann::json> docs;
  for (const char* planners : {"astar", "astar,rrt"}) {
    const auto out = dir / (std::string(planners).size() > 5 ? "two.json" : "one.json");
    ASSERT_EQ(test::run(kSim + " bench --quiet --world indoor --reps 1 --planners " + planners + " --json " + out.string()).exit_code, 0);
    docs.push_back(nlohmann::json::parse(test::read_file(out)));
  }
  std::vector<std::string> keys[2];
  for (int k = 0; k < 2; ++k)
    for (const auto& [key, value] : docs[k].items()) keys[k].push_back(key);
  EXPECT_EQ(keys[0], keys[1]);
  for (const auto& d : docs) {
    EXPECT_EQ(d["schema"], "dqp-bench/2");
    EXPECT_EQ(d["command_line"][1], "bench");
    EXPECT_FALSE(d["commit"].get<std::string>().empty());
    EXPECT_GE(d["machine"]["cores"].get<int>(), 1);
    EXPECT_EQ(d["config"]["resolution"], "1");
  }
  EXPECT_EQ(docs[0]["planners"].size(), 1u);
  EXPECT_EQ(docs[1]["planners"].size(), 2u);
}

}  // namespace dqp::sim
