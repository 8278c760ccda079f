#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include <dqp/config/planner_options.hpp>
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

namespace dqp::sim {

// A campaign: several planners, runs spread over worker processes, gives the
// same runs as one process, and a table with a row per planner.
TEST(Bench, APlannerListOverWorkersGivesTheRunsOfOneProcess) {
  const auto dir = test::temp_dir("bench-campaign");
  const std::string base = kSim + " bench --quiet --world indoor --planners astar,fixed-q:50,rrt --reps 3";
  const auto serial = run(base + " --jobs 1 --json " + (dir / "one.json").string());
  ASSERT_EQ(serial.exit_code, 0) << serial.err;
  const auto parallel =
      run(base + " --jobs 3 --json " + (dir / "three.json").string() + " --markdown " + (dir / "t.md").string() +
          " --svg " + (dir / "p.svg").string());
  ASSERT_EQ(parallel.exit_code, 0) << parallel.err;
  EXPECT_EQ(test::count_lines(parallel.out), 3);  // one summary line per planner
  const auto one = nlohmann::json::parse(test::read_file(dir / "one.json"));
  const auto three = nlohmann::json::parse(test::read_file(dir / "three.json"));
  ASSERT_EQ(three["planners"].size(), 3u);
  for (std::size_t p = 0; p < 3; ++p) {
    const auto& a = one["planners"][p];
    const auto& b = three["planners"][p];
    EXPECT_EQ(a["planner"], b["planner"]);
    ASSERT_EQ(b["runs"].size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(b["runs"][k]["seed"], k + 1);
      EXPECT_EQ(a["runs"][k]["path_length_m"], b["runs"][k]["path_length_m"]) << a["planner"] << " seed " << k + 1;
    }
  }
  const std::string md = test::read_file(dir / "t.md");
  for (const char* row : {"| astar |", "| fixed-q:50 |", "| rrt |"}) EXPECT_NE(md.find(row), std::string::npos) << row;
  const std::string svg = test::read_file(dir / "p.svg");
  EXPECT_NE(svg.find("plan time per plan"), std::string::npos);
  for (const char* name : {">astar<", ">fixed-q:50<", ">rrt<"}) EXPECT_NE(svg.find(name), std::string::npos) << name;
  std::size_t dots = 0;
  for (std::size_t at = svg.find("<circle"); at != std::string::npos; at = svg.find("<circle", at + 1)) ++dots;
  EXPECT_EQ(dots, 2u * 3 * 3);  // a length and a plan time per run
  // The same campaign as two shards (a job array) and a merge.
  for (const char* shard : {"1/2", "2/2"})
    ASSERT_EQ(run(base + " --shard " + shard + " --json " + (dir / (std::string("s") + shard[0] + ".json")).string()).exit_code, 0);
  const auto merged = run(kSim + " bench --merge " + (dir / "s1.json").string() + " " + (dir / "s2.json").string() +
                          " --json " + (dir / "merged.json").string());
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  const auto m = nlohmann::json::parse(test::read_file(dir / "merged.json"));
  ASSERT_EQ(m["planners"].size(), 3u);
  for (std::size_t p = 0; p < 3; ++p) {
    ASSERT_EQ(m["planners"][p]["runs"].size(), 3u);
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_EQ(m["planners"][p]["runs"][k]["path_length_m"], one["planners"][p]["runs"][k]["path_length_m"]);
    EXPECT_EQ(m["planners"][p]["length_m"], one["planners"][p]["length_m"]);
  }
  const auto twice = run(kSim + " bench --merge " + (dir / "s1.json").string() + " " + (dir / "s1.json").string());
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.err.find("two shards"), std::string::npos) << twice.err;
  const auto bad = run(kSim + " bench --quiet --world nosuch --planners astar,rrt --reps 2 --jobs 2");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("nosuch"), std::string::npos) << bad.err;
  EXPECT_EQ(test::count_lines(bad.err), 1) << bad.err;
}

}  // namespace dqp::sim

namespace dqp::sim {

namespace {
nlohmann::json plan_report(const std::string& args, const std::string& tag) {
  const auto dir = test::temp_dir("cli-modes");
  const auto path = dir / (tag + ".json");
  const auto r = run(kSim + " plan --world indoor " + args + " --report " + path.string());
  EXPECT_EQ(r.exit_code, 0) << args << ": " << r.err;
  return nlohmann::json::parse(test::read_file(path));
}
}  // namespace

// The report's window terms are the ones the plan used, not a second
// computation beside it: W follows from them, and a plan that needed no
// window (start and goal in one cell) reports none.
TEST(Cli, PlanReportsTheWindowTermsItsPlannerUsed) {
  const auto planned = plan_report("", "terms");
  ASSERT_TRUE(planned.contains("complexity_terms"));
  EXPECT_GE(planned["complexity_terms"]["obstacles"].get<int>(), 1);
  const double complexity = planned["complexity"].get<double>();
  EXPECT_GT(complexity, 0.0);
  const auto& terms = planned["complexity_terms"];
  EXPECT_EQ(planned["window"].get<int>(),
            std::clamp(static_cast<int>(std::lround(terms["window_scale"].get<double>() * complexity)),
                       terms["window_min"].get<int>(), terms["window_max"].get<int>()));
  const auto one_cell = plan_report("--start 2,2 --goal 2.2,2.1", "one-cell");
  EXPECT_EQ(one_cell["window"].get<int>(), 0);
  EXPECT_FALSE(one_cell.contains("complexity_terms"));
}

TEST(Cli, PaperModeSwitchesOffEveryExtraAndEachExtraSwitchesAlone) {
  const auto paper = plan_report("--paper", "paper");
  EXPECT_EQ(paper["moves"], 4);
  EXPECT_EQ(paper["q_init"], "uniform");
  EXPECT_FALSE(paper["warm_start"].get<bool>());
  EXPECT_FALSE(paper["backward_replay"].get<bool>());
  EXPECT_FALSE(paper["risk_discount"].get<bool>());
  const auto& pr = paper["refinement"];
  EXPECT_EQ(pr["prune_margin_m"], 0.0);
  EXPECT_EQ(pr["max_knot_spacing_m"], 0.0);
  EXPECT_EQ(pr["tighten_rounds"], 0);
  EXPECT_EQ(pr["spline_repair_rounds"], 0);
  EXPECT_TRUE(pr["spline"].get<bool>());
  const auto extras = plan_report("", "default");
  EXPECT_TRUE(extras["risk_discount"].get<bool>());
  EXPECT_GT(extras["refinement"]["tighten_rounds"].get<int>(), 0);
  EXPECT_GT(extras["refinement"]["prune_margin_m"].get<double>(), 0.0);
  // One extra back on in paper mode: only it changes.
  const auto tightened = plan_report("--paper --tighten on", "tight");
  EXPECT_GT(tightened["refinement"]["tighten_rounds"].get<int>(), 0);
  EXPECT_EQ(tightened["refinement"]["prune_margin_m"], 0.0);
  EXPECT_LT(tightened["pruned_length_m"].get<double>(), paper["pruned_length_m"].get<double>() - 0.01)
      << "tightening pulls the pruned path onto the corners";
  // Without the spline the trajectory is the pruned polyline.
  const auto polyline = plan_report("--paper --spline off", "poly");
  EXPECT_NEAR(polyline["path_length_m"].get<double>(), polyline["pruned_length_m"].get<double>(), 1e-6);
  EXPECT_GT(paper["path_length_m"].get<double>(), paper["pruned_length_m"].get<double>() + 1e-6);
  // Paper-mode Q-learning has no risk term: the risk weight leaves its training as it was,
  // and the discount, switched on, changes the route it learns.
  const auto light = plan_report("--paper --planner fixed-q:300 --risk-weight 0", "w0");
  const auto heavy = plan_report("--paper --planner fixed-q:300 --risk-weight 5", "w5");
  EXPECT_EQ(light["rewards"], heavy["rewards"]);
  EXPECT_EQ(light["raw_length_m"], heavy["raw_length_m"]);
  const auto discounted = plan_report("--paper --planner fixed-q:300 --risk-weight 5 --risk-discount on", "d5");
  EXPECT_NE(discounted["raw_length_m"], heavy["raw_length_m"]);
  expect_bad_input("plan --world indoor --spline-repair sometimes", "--spline-repair 'sometimes': expected on or off");
}

}  // namespace dqp::sim

namespace dqp::sim {

TEST(Cli, IterationEfficiencyNamesTheFewestEpisodesThatWereEnough) {
  const auto dynamic = plan_report("--paper --efficiency", "eff");
  const auto& e = dynamic["iteration_efficiency"];
  const int used = e["episodes"].get<int>(), enough = e["enough"].get<int>(), stride = e["checkpoint_stride"].get<int>();
  EXPECT_EQ(used, dynamic["episodes"].get<int>());
  ASSERT_GE(enough, 1);
  ASSERT_LE(enough, used);
  EXPECT_NEAR(e["ratio"].get<double>(), static_cast<double>(used) / enough, 1e-9);
  const double final_length = dynamic["path_length_m"].get<double>();
  // Training stopped after `enough` episodes on the same seed flies within 5 % ...
  const auto enough_plan = plan_report("--paper --planner fixed-q:" + std::to_string(enough), "enough");
  EXPECT_LE(enough_plan["path_length_m"].get<double>(), final_length * 1.05);
  // ... and one checkpoint earlier it did not (no greedy path, or a longer one).
  if (enough > stride) {
    const auto dir = test::temp_dir("cli-modes");
    const auto r = run(kSim + " plan --world indoor --paper --planner fixed-q:" + std::to_string(enough - stride) +
                       " --report " + (dir / "before.json").string());
    if (r.exit_code == 0)
      EXPECT_GT(nlohmann::json::parse(test::read_file(dir / "before.json"))["path_length_m"].get<double>(), final_length * 1.05);
    else
      EXPECT_EQ(r.exit_code, 1) << r.err;
  }
  expect_bad_input("plan --world indoor --planner astar --efficiency", "--efficiency measures Q-learning");
  expect_bad_input("bench --mode fly --efficiency --reps 1", "--efficiency retrains known-map plans");
}

// An output that cannot be written (a full disk) is reported, and the
// others are still written: a campaign's data is not lost to its plots.
TEST(Bench, AFailedOutputKeepsTheOthers) {
  const auto dir = test::temp_dir("bench-full");
  const auto r = run(kSim + " bench --quiet --world indoor --planners astar --reps 2 --svg /dev/full --json " +
                     (dir / "runs.json").string() + " --markdown " + (dir / "t.md").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/dev/full: write failed"), std::string::npos) << r.err;
  EXPECT_EQ(test::count_lines(r.err), 1) << r.err;
  const auto doc = nlohmann::json::parse(test::read_file(dir / "runs.json"));
  EXPECT_EQ(doc["planners"][0]["runs"].size(), 2u);
  EXPECT_NE(test::read_file(dir / "t.md").find("| astar |"), std::string::npos);
}

}  // namespace dqp::sim

namespace dqp::sim {

namespace {

// A ROS map (0.1 m pixels) of three rooms in a row, 20 x 10 m, joined by
// 1.4 m doors at different heights in 0.2 m walls: a user's first map.
std::filesystem::path rooms_with_doors(const std::filesystem::path& dir) {
  const int w = 200, h = 100;
  std::string pixels(static_cast<std::size_t>(w * h), static_cast<char>(254));
  auto wall = [&](int x0, int y0, int x1, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) pixels[static_cast<std::size_t>(y * w + x)] = 0;
  };
  wall(0, 0, w, 2), wall(0, h - 2, w, h), wall(0, 0, 2, h), wall(w - 2, 0, w, h);
  for (const auto& [x, door] : {std::pair{66, 63}, {133, 23}}) {
    wall(x, 0, x + 2, door);
    wall(x, door + 14, x + 2, h);
  }
  test::write_file(dir / "rooms.pgm", "P5\n200 100\n255\n" + pixels);
  test::write_file(dir / "rooms.yaml", "image: rooms.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\n"
                                       "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  return dir / "rooms.yaml";
}

// Runs `args`; when it finds no way, its one reason names the resolution
// that opens it, and that resolution finds the way.
void finds_the_way_or_names_the_resolution(const std::string& args) {
  const auto first = run(kSim + " " + args);
  if (first.exit_code == 0) return;
  ASSERT_EQ(first.exit_code, 1) << args << "\n" << first.err;
  const std::size_t at = first.err.find("--resolution ");
  ASSERT_NE(at, std::string::npos) << args << ": the refusal names no resolution\n" << first.err;
  const std::string resolution = first.err.substr(at + 13, first.err.find(' ', at + 13) - at - 13);
  const auto second = run(kSim + " " + args + " --resolution " + resolution);
  EXPECT_EQ(second.exit_code, 0) << args << " --resolution " << resolution << "\n" << second.err;
}

}  // namespace

TEST(FirstContact, RoomsJoinedByDoorsFindTheWayOrNameTheResolutionThatDoes) {
  const auto dir = test::temp_dir("first-contact");
  const std::string map = rooms_with_doors(dir).string();
  // At the defaults (1 m cells for plan, 0.5 m for fly) the doors close.
  const auto plan = run(kSim + " plan --world " + map + " --start 2,5 --goal 18,5");
  EXPECT_EQ(plan.exit_code, 1);
  EXPECT_NE(plan.err.find("--resolution 0.5 opens it"), std::string::npos) << plan.err;
  EXPECT_EQ(count_lines(plan.err), 1) << plan.err;
  finds_the_way_or_names_the_resolution("plan --world " + map + " --start 2,5 --goal 18,5");
  finds_the_way_or_names_the_resolution("fly --quiet --world " + map + " --start 2,5 --goal 18,5");
  // Where the grid is not the cause, no resolution is named.
  const auto closed = run(kSim + " plan --world " + map + " --start 2,5 --goal 18,5 --robot-radius 0.8");
  EXPECT_EQ(closed.exit_code, 1);
  EXPECT_NE(closed.err.find("at any resolution"), std::string::npos) << closed.err;
}

}  // namespace dqp::sim

namespace dqp {

// Paper mode's missions plan once, at the robot radius alone: a failed plan
// fails the mission and no margin is added (an explicit --margin still is).
TEST(Cli, PaperModeMissionsPlanOnceWithoutAMargin) {
  char why[160];
  PlannerOptions o;
  PlannerChoice recommended, paper;
  ASSERT_TRUE(choose_planner(o, recommended, why, sizeof why)) << why;
  o.paper = true;
  ASSERT_TRUE(choose_planner(o, paper, why, sizeof why)) << why;
  FlightOptions f;
  EXPECT_DOUBLE_EQ(flight_margin(recommended, f), 0.15);
  EXPECT_DOUBLE_EQ(flight_margin(paper, f), 0.0);
  EXPECT_DOUBLE_EQ(planning_safety(paper, f).robot_radius, paper.safety.robot_radius);
  EXPECT_EQ(make_node_params(paper, f, 1).mission.max_plan_attempts, 1);
  EXPECT_EQ(make_node_params(paper, f, 1).mission.tight_radius, 0.0);
  EXPECT_EQ(make_node_params(recommended, f, 1).mission.max_plan_attempts, MissionParams{}.max_plan_attempts);
  f.margin = 0.3;
  EXPECT_DOUBLE_EQ(flight_margin(paper, f), 0.3);
}

}  // namespace dqp
