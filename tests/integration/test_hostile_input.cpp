// The CLI contract under hostile input: exit 0 (done), 1 (no path, mission
// failed) or 2 (bad input, one line that says why), never a crash, a hang, a
// sanitizer report, more memory than the input's capacity-bounded need, or a
// success that breaks its own checks. One regression test per class of
// failure found, then a sweep of mutated files and extreme option values.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <random>

#include "hostile.hpp"

namespace dqp::sim {

namespace {

const char* kRosTail = "resolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n";

// A 2 x 2 m free PGM and its YAML, for the cases that change one field.
std::filesystem::path good_ros_map(const std::filesystem::path& dir) {
  std::string pgm = "P5\n20 20\n255\n";
  pgm.append(400, static_cast<char>(254));
  test::write_file(dir / "free.pgm", pgm);
  test::write_file(dir / "free.yaml", std::string("image: free.pgm\n") + kRosTail);
  return dir / "free.yaml";
}

// A serpentine MovingAI maze: one corridor of width x height / 2 cells.
std::string serpentine(int side) {
  std::string map = "type octile\nheight " + std::to_string(side) + "\nwidth " + std::to_string(side) + "\nmap\n";
  for (int r = 0; r < side; ++r) {
    std::string row(static_cast<std::size_t>(side), r % 2 == 0 ? '.' : '@');
    if (r % 2 == 1) row[(r / 2) % 2 == 0 ? side - 1 : 0] = '.';
    map += row + "\n";
  }
  return map;
}

}  // namespace

TEST(HostileInput, LibraryExceptionsAreBadInputNotInternalErrors) {
  const auto dir = test::temp_dir("hostile-exceptions");
  std::filesystem::create_directories(dir / "adir");
  test::write_file(dir / "dir.yaml", std::string("image: adir\n") + kRosTail);
  test::write_file(dir / "empty.yaml", std::string("image: \"\"\n") + kRosTail);
  test::write_file(dir / "name.json", R"({"name": 5, "size": [10, 10]})");
  test::write_file(dir / "overflow.json", R"({"size": [1e999, 10]})");
  test::write_file(dir / "type.yaml", std::string("image: [1, 2]\n") + kRosTail);
  expect_refused("plan --world " + (dir / "dir.yaml").string(), "is a directory");
  expect_refused("plan --world " + (dir / "empty.yaml").string(), "field 'image' is empty");
  expect_refused("plan --world " + (dir / "name.json").string(), "field 'name' must be a string");
  expect_refused("plan --world " + (dir / "overflow.json").string(), "not valid JSON");
  expect_refused("plan --world " + (dir / "type.yaml").string(), "field 'image' has the wrong type");
}

TEST(HostileInput, SizesAreCheckedAgainstLimitsBeforeAnythingIsAllocatedOrRead) {
  const auto dir = test::temp_dir("hostile-sizes");
  test::write_file(dir / "huge.map", "type octile\nheight 100000\nwidth 100000\nmap\n");
  test::write_file(dir / "claims.map", "type octile\nheight 4096\nwidth 4096\nmap\n....\n");
  test::write_file(dir / "huge.json", R"({"size": [10000, 10000]})");
  test::write_file(dir / "astronomic.json", R"({"size": [1e300, 1e300]})");
  test::write_file(dir / "claims.pgm", "P5\n4000 4000\n255\n\x01\x02");
  test::write_file(dir / "claims.yaml", std::string("image: claims.pgm\n") + kRosTail);
  test::write_file(dir / "zero.yaml", std::string("image: /dev/zero\n") + kRosTail);
  const std::string at = " --start 1,1 --goal 2,2";
  expect_refused("plan --world " + (dir / "huge.map").string() + at, "expected 1..4096");
  expect_refused("plan --world " + (dir / "claims.map").string() + at, "bytes of rows follow");
  expect_refused("plan --world " + (dir / "huge.json").string() + at, "over the simulator's limit");
  expect_refused("plan --world " + (dir / "astronomic.json").string() + at, "within +-1e6 m");
  expect_refused("plan --world " + (dir / "claims.yaml").string() + at, "truncated");
  expect_refused("plan --world " + (dir / "zero.yaml").string() + at, "not a regular file");
}

TEST(HostileInput, ExtremeValuesAreRangeErrorsNotUndefinedBehaviour) {
  const auto dir = test::temp_dir("hostile-ub");
  test::write_file(dir / "far.json", R"({"size": [10, 10], "walls": [[9e5, 0, 9e5, 5]], "trees": [[-9e5, 3, 9.5e5]]})");
  // Coordinates far beyond the world are clipped, not overflowed: the tree of
  // radius 9.5e5 m centred 9e5 m away covers the whole world.
  expect_refused("plan --world " + (dir / "far.json").string() + " --start 1,1 --goal 2,2", "start");
  expect_refused("plan --robot-radius 1e300", "--robot-radius: 1e300 is out of range [0, 10]");
  expect_refused("plan --risk-zone 1e12", "--risk-zone: 1e12 is out of range [0, 20]");
  expect_refused("fly --wind 1e9", "--wind: 1e9 is out of range [0, 50]");
  expect_refused("plan --resolution 1e-300", "--resolution: 1e-300 is out of range [0.01, 100]");
  expect_refused("plan --resolution 1e300", "out of range");
  expect_refused("plan --max-episodes 99999999999", "--max-episodes");
  expect_refused("fly --beams 100000", "--beams: 100000 is out of range 1..2048");
  expect_refused("fly --lidar-noise nan", "out of range [0, 1]");
}

TEST(HostileInput, NoSuccessThatBreaksItsOwnChecks) {
  const auto dir = test::temp_dir("hostile-wrong");
  good_ros_map(dir);
  test::write_file(dir / "nan.yaml", "image: free.pgm\nresolution: 0.1\norigin: [0, 0, .nan]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n");
  expect_refused("plan --robot-radius 3e9", "out of range");
  expect_refused("plan --world " + (dir / "nan.yaml").string() + " --start 0.5,0.5 --goal 1.5,1.5", "yaw must be 0");
  expect_refused("fly --max-time 5 --quiet --trace /dev/full", "/dev/full: write failed");
  expect_refused("plan --report /dev/full", "/dev/full: write failed");
  expect_refused("plan --svg /dev/full", "/dev/full: write failed");
  const auto out = test::run("sh -c '" + kSim + " plan --world indoor > /dev/full'");
  EXPECT_EQ(out.exit_code, 2);
  EXPECT_NE(out.err.find("cannot write to standard output"), std::string::npos) << out.err;
  // A plan that succeeds keeps the robot radius from the truth everywhere.
  const auto report = dir / "r.json";
  const Outcome ok = run_bounded("plan --world outdoor --robot-radius 2 --risk-zone 2 --report " + report.string());
  expect_contract(ok, "plan --robot-radius 2");
  if (ok.r.exit_code == 0) {
    const auto j = nlohmann::json::parse(test::read_file(report));
    EXPECT_GE(j["min_clearance_m"].get<double>(), 2.0 - 1e-9);
  }
}

TEST(HostileInput, NothingHangs) {
  const auto dir = test::temp_dir("hostile-hangs");
  ASSERT_EQ(::mkfifo((dir / "fifo.json").c_str(), 0600), 0);
  expect_refused("plan --world " + (dir / "fifo.json").string(), "not a regular file");
  // Bus logs too: every host tool reads files through the same check.
  expect_refused("draw-log --log " + (dir / "fifo.json").string() + " --svg " + (dir / "x.svg").string(), "not a regular file");
  expect_refused("decode /dev/zero", "not a regular file", DQP_CAN_BINARY);
  expect_refused("--replay /dev/zero --area 0,0,10,10", "not a regular file", DQP_REPLAY_BINARY);
  expect_refused("plan --risk-weight 1000", "--risk-weight: 1000 is out of range [0, 10]");
  // A maze whose one corridor Q-learning does not find: paper-mode training
  // ends at its first episode of 100,000 steps (Plannie's rule) instead of
  // running 3000 of them.
  test::write_file(dir / "maze.map", serpentine(61));
  const auto report = dir / "maze.json";
  const std::string maze = "plan --world " + (dir / "maze.map").string() + " --start 0.5,60.5 --goal 0.5,0.5 --planner fixed-q:3000 --paper --report " + report.string();
  const Outcome o = run_bounded(maze);
  expect_contract(o, maze);
  const auto j = nlohmann::json::parse(test::read_file(report));
  EXPECT_TRUE(j["abandoned"].get<bool>() || j["ok"].get<bool>()) << j.dump();
  EXPECT_LE(j["training_steps"].get<long long>(), 20'000'000);
}

TEST(HostileInput, LimitsAreReportedAsWhatTheyAre) {
  const auto dir = test::temp_dir("hostile-limits");
  // One corridor of some 20,000 cells: longer than any path the board holds.
  test::write_file(dir / "long.map", serpentine(201));
  for (const char* planner : {"astar", "dynamic-q"})
    expect_refused("plan --world " + (dir / "long.map").string() + " --start 0.5,200.5 --goal 0.5,0.5 --planner " + planner,
                   "waypoints this board holds (max_path)");
  expect_refused("plan --planner fixed-q:-5", "fixed-q:N must be a whole number 1..");
  // Bytes of a binary file are not echoed raw.
  test::write_file(dir / "binary.map", std::string("type octile\n\x1b[31m\x01\xff\xfe junk\n"));
  expect_refused("plan --world " + (dir / "binary.map").string(), "unexpected header word '?[31m?");
}

// Mutated map files and extreme option values: whatever the input, the run
// ends within the contract.
TEST(HostileInput, SweepOfMutatedFilesAndExtremeOptions) {
  const auto dir = test::temp_dir("hostile-sweep");
  std::mt19937 rng(20261216);
  const std::string world_json =
      R"({"name": "s", "size": [8, 6], "border": true, "wall_thickness": 0.2, "walls": [[4, 0, 4, 4]],
          "trees": [[2, 4.5, 0.4], [6, 1.5, 0.3]], "start": [1, 1], "goal": [7, 1]})";
  std::string pgm = "P5\n# dqp\n40 30\n255\n";
  for (int i = 0; i < 1200; ++i) pgm.push_back(static_cast<char>(i % 40 == 20 && i / 40 < 20 ? 0 : 254));
  const std::string yaml = std::string("image: m.pgm\nresolution: 0.2\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n") +
                           "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  const std::string movingai = "type octile\nheight 6\nwidth 8\nmap\n........\n..@@....\n..@.....\n..@..T..\n........\n........\n";
  auto mutate = [&](std::string s) {
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !s.empty(); ++e) {
      const std::size_t at = rng() % s.size();
      switch (rng() % 5) {
        case 0: s[at] = static_cast<char>(rng()); break;                                  // a byte changed
        case 4:                                                                            // a digit changed
          if (s[at] >= '0' && s[at] <= '9') s[at] = static_cast<char>('0' + rng() % 10);
          break;
        case 1: s.erase(at, 1 + rng() % 8); break;                                         // bytes lost
        case 2: s.insert(at, std::string(1 + rng() % 3, "0123456789-.e[]{},:\"\n"[rng() % 22])); break;
        default: s = s.substr(0, at); break;                                               // truncated
      }
    }
    return s;
  };
  int runs = 0, refused = 0, loaded = 0;
  // Fewer under the sanitizers (some 20x slower): the release build runs them all.
  for (int k = 0; k < (kSanitized ? 12 : 30); ++k) {
    const std::string n = std::to_string(k);
    test::write_file(dir / ("w" + n + ".json"), mutate(world_json));
    test::write_file(dir / ("m" + n + ".map"), mutate(movingai));
    test::write_file(dir / ("r" + n + ".yaml"), mutate(yaml));
    test::write_file(dir / "m.pgm", k % 2 ? mutate(pgm) : pgm);
    for (const std::string file : {"w" + n + ".json", "m" + n + ".map", "r" + n + ".yaml"}) {
      const std::string args = "plan --world " + (dir / file).string() + " --start 1,1 --goal 7,5 --resolution 0.25";
      const Outcome o = run_bounded(args);
      expect_contract(o, args);
      ++runs;
      refused += o.r.exit_code == 2;
      loaded += o.r.exit_code != 2;
    }
  }
  const char* values[] = {"-1", "0", "1e-308", "1e308", "nan", "inf", "-inf", "abc", "\"\""};
  for (const char* option : {"--resolution", "--robot-radius", "--risk-zone", "--risk-weight", "--max-episodes", "--moves",
                             "--seed"}) {
    for (const char* v : values) {
      const std::string args = std::string("plan --world indoor ") + option + " " + v;
      expect_contract(run_bounded(args), args);
      ++runs;
    }
  }
  for (const char* option : {"--wind", "--lidar-range", "--lidar-rate", "--lidar-noise", "--lidar-dropout", "--beams",
                             "--speed", "--height", "--margin", "--plan-deadline-ms"}) {
    for (const char* v : {"-1", "0", "1e-308", "1e308", "nan"}) {
      const std::string args = std::string("fly --world outdoor --quiet --max-time 3 ") + option + " " + v;
      expect_contract(run_bounded(args), args);
      ++runs;
    }
  }
  // The campaign's own options: worker counts, shards, planner lists, merges of files that are not results.
  test::write_file(dir / "not-a-result.json", mutate(R"({"mode": "plan", "world": "indoor", "planner": "astar", "runs": [{"seed": 1}]})"));
  for (const std::string& extra : std::vector<std::string>{"--jobs -1", "--jobs 1e9", "--jobs abc", "--shard 0/0", "--shard 3/2", "--shard 1/", "--shard -1/-1", "--shard 9999999999/1",
        "--planners ,", "--planners astar,,rrt", "--planners fixed-q:99999999999", "--reps 0", "--svg /dev/full",
        "--planners ompl-", "--planners ompl-rrtstar:1e300", "--planners ompl-bitstar:-inf", "--tighten nan",
        "--merge " + (dir / "not-a-result.json").string(), "--merge " + dir.string(), "--merge /dev/zero"}) {
    const std::string args = "bench --quiet --world indoor --reps 1 " + extra;
    expect_contract(run_bounded(args), args);
    ++runs;
  }
  // The tools that read bus logs and campaign results: mutated logs of a
  // whole flight to dqp-replay and dqp-can, mutated shards to bench --merge.
  const std::string log = whole_flight_log(dir);
  ASSERT_EQ(test::run(kSim + " bench --quiet --world indoor --planners astar --reps 2 --json " + (dir / "shard.json").string()).exit_code, 0);
  const std::string shard = test::read_file(dir / "shard.json");
  for (int k = 0; k < (kSanitized ? 4 : 10); ++k) {
    const std::string n = std::to_string(k);
    test::write_file(dir / ("l" + n + ".log"), mutate(log));
    test::write_file(dir / ("s" + n + ".json"), mutate(shard));
    const std::string l = (dir / ("l" + n + ".log")).string();
    for (const auto& [program, args] : std::vector<std::pair<std::string, std::string>>{
             {kReplay, "--replay " + l + kArea + " --quiet"}, {kCan, "decode " + l}, {kCan, "stats " + l},
             {kSim, "bench --quiet --merge " + (dir / ("s" + n + ".json")).string() + " " + (dir / "shard.json").string()}}) {
      expect_contract(run_bounded(args, program), args);
      ++runs;
    }
  }
  EXPECT_GT(refused, kSanitized ? 8 : 20) << "the mutations should break many files";
  EXPECT_GT(loaded, kSanitized ? 1 : 5) << "and leave some loadable, so that plans run on them too";
  std::printf("hostile sweep: %d runs, %d map files refused, %d planned on\n", runs, refused, loaded);
}

}  // namespace dqp::sim
