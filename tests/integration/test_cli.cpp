#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support.hpp"

namespace dqp::sim {

using test::count_lines;
using test::run;

namespace {

const std::string kSim = DQP_SIM_BINARY;

void expect_bad_input(const std::string& args, const std::string& needle) {
  test::expect_one_line_refusal(kSim + " " + args, needle);
}

}  // namespace

TEST(Cli, HelpExitsZero) {
  const auto top = run(kSim + " --help");
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("plan"), std::string::npos);
  const auto plan = run(kSim + " plan --help");
  EXPECT_EQ(plan.exit_code, 0);
  for (const char* option : {"--world", "--start", "--goal", "--planner", "--resolution", "--seed", "--path", "--report", "--svg"})
    EXPECT_NE(plan.out.find(option), std::string::npos) << option;
}

TEST(Cli, PlanWritesPathReportAndPicture) {
  const auto dir = test::temp_dir("cli");
  const auto r = run(kSim + " plan --world indoor --seed 3 --path " + (dir / "p.csv").string() + " --report " +
                     (dir / "r.json").string() + " --svg " + (dir / "p.svg").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = test::read_file(dir / "p.csv");
  EXPECT_EQ(csv.rfind("x,y,z\n", 0), 0u);
  EXPECT_GT(count_lines(csv), 100);
  const auto report = nlohmann::json::parse(test::read_file(dir / "r.json"));
  for (const char* key : {"ok", "path_length_m", "plan_ms", "episodes", "window", "rewards", "static_bytes"})
    EXPECT_TRUE(report.contains(key)) << key;
  EXPECT_TRUE(report["ok"].get<bool>());
  EXPECT_EQ(report["rewards"].size(), report["episodes"].get<std::size_t>());
  EXPECT_TRUE(report["collision_free"].get<bool>());
  const std::string svg = test::read_file(dir / "p.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("cubic spline trajectory"), std::string::npos);
}

TEST(Cli, SameSeedSameReport) {
  const auto dir = test::temp_dir("cli-seed");
  for (int i = 0; i < 2; ++i)
    ASSERT_EQ(run(kSim + " plan --world outdoor --seed 5 --path " + (dir / ("p" + std::to_string(i))).string()).exit_code, 0);
  EXPECT_EQ(test::read_file(dir / "p0"), test::read_file(dir / "p1"));
}

TEST(Cli, BadInputIsOneLineAndExitTwo) {
  const auto dir = test::temp_dir("cli-bad");
  test::write_file(dir / "broken.yaml", "image: nothing.pgm\nresolution: 0.1\n");
  test::write_file(dir / "broken.map", "type octile\nheight 2\nwidth 2\nmap\n..\n");
  expect_bad_input("plan --planner warp-drive", "dynamic-q");
  expect_bad_input("plan --planner fixed-q:0", "fixed-q:N");
  expect_bad_input("plan --start 50,2", "outside the map");
  expect_bad_input("plan --start 2", "X,Y");
  expect_bad_input("plan --goal 2,2,x", "X,Y");
  expect_bad_input("plan --start 15.0,5.0", "start");          // inside the wall x = 15
  expect_bad_input("plan --world nowhere.yaml", "nowhere.yaml");
  expect_bad_input("plan --world " + (dir / "broken.yaml").string(), "broken.yaml");
  expect_bad_input("plan --world " + (dir / "broken.map").string(), "broken.map");
  expect_bad_input("plan --world " + (dir / "broken.map").string(), "rows");
  expect_bad_input("plan --resolution 0.01", "capacity");
  expect_bad_input("plan --resolution -1", "resolution");
  expect_bad_input("plan --q-init magic", "--q-init");
  expect_bad_input("plan --frobnicate", "frobnicate");
  expect_bad_input("", "subcommand");
}

TEST(Cli, UnreachableGoalExitsOneWithAReason) {
  const auto dir = test::temp_dir("cli-walled");
  // A MovingAI map whose right half is walled off.
  std::string map = "type octile\nheight 6\nwidth 10\nmap\n";
  for (int row = 0; row < 6; ++row) map += "....@.....\n";
  test::write_file(dir / "walled.map", map);
  const auto r = run(kSim + " plan --world " + (dir / "walled.map").string() + " --start 1.5,2.5 --goal 8.5,2.5");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no path"), std::string::npos) << r.err;
}

}  // namespace dqp::sim
