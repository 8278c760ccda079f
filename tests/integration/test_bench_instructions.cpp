// bench --instructions: each plan's instructions counted under callgrind, the
// paper's CPU column without the machine's speed in it. Valgrind cannot run a
// sanitized binary, so these tests are built where the sanitizers are off and
// ./dqp test runs them on host-release (ctest -R '^BenchUnderValgrind[.]').
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support.hpp"

namespace dqp::sim {

namespace {
const std::string kSim = DQP_SIM_BINARY;

const nlohmann::json& summary_of(const nlohmann::json& doc, const std::string& planner) {
  for (const auto& p : doc["planners"])
    if (p["planner"] == planner) return p;
  static const nlohmann::json none;
  ADD_FAILURE() << "no summary for " << planner;
  return none;
}
}  // namespace

// The first K seeds of each planner are counted, one count per plan, by a run
// that planned what the timed run planned; the anytime OMPL peer, which plans
// until its time limit, is not counted; the count is the same every time.
TEST(BenchUnderValgrind, CountsEachPlanOfTheFirstSeeds) {
  const auto dir = test::temp_dir("bench-instructions");
  const std::string planners = "astar,dynamic-q,ompl-rrtconnect,ompl-rrtstar:20";
  const std::string base = kSim + " bench --quiet --mode plan --world indoor --resolution 1 --reps 2 --jobs 2 --planners " +
                           planners + " --instructions 1";
  const auto r = test::run(base + " --json " + (dir / "a.json").string() + " --markdown " + (dir / "a.md").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(test::read_file(dir / "a.json"));
  for (const char* planner : {"astar", "dynamic-q", "ompl-rrtconnect"}) {
    const auto& s = summary_of(doc, planner);
    const auto& first = s["runs"][0];
    ASSERT_TRUE(first.contains("instructions")) << planner;
    EXPECT_EQ(first["instructions"]["plans"], 1) << planner;
    EXPECT_TRUE(first["instructions"]["same_result"].get<bool>()) << planner;
    EXPECT_EQ(first["instructions"]["length_m"], first["path_length_m"]) << planner;
    // A plan of this map is millions of instructions for every planner (the
    // flood fills and the refinement alone walk its 1,200 cells many times).
    EXPECT_GT(first["instructions"]["mean"].get<double>(), 1e6) << planner;
    EXPECT_FALSE(s["runs"][1].contains("instructions")) << planner << ": only the first seed is counted";
    EXPECT_EQ(s["instructions_per_plan"]["mean"], first["instructions"]["mean"]) << planner;
  }
  const auto& anytime = summary_of(doc, "ompl-rrtstar:20");
  EXPECT_FALSE(anytime.contains("instructions_per_plan"));
  EXPECT_FALSE(anytime["runs"][0].contains("instructions"));
  const std::string md = test::read_file(dir / "a.md");
  EXPECT_NE(md.find("| M instructions per plan |"), std::string::npos) << md;
  EXPECT_NE(md.find("| ompl-rrtstar:20 |"), std::string::npos) << md;

  // Callgrind counts what ran, not how fast: a second campaign counts the same.
  const auto again = test::run(kSim + " bench --quiet --mode plan --world indoor --resolution 1 --reps 1 --planners "
                                      "astar,dynamic-q --instructions 1 --json " + (dir / "b.json").string());
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const auto doc2 = nlohmann::json::parse(test::read_file(dir / "b.json"));
  for (const char* planner : {"astar", "dynamic-q"})
    EXPECT_EQ(summary_of(doc2, planner)["instructions_per_plan"]["mean"], summary_of(doc, planner)["instructions_per_plan"]["mean"])
        << planner;
}

// In a mission every (re)plan is counted: as many counts as the run has plan
// jobs (a job's retried attempts are one plan, as in its CPU ms per plan).
TEST(BenchUnderValgrind, CountsEveryReplanOfAMission) {
  const auto dir = test::temp_dir("bench-instructions-fly");
  const auto r = test::run(kSim + " bench --quiet --mode fly --world indoor --resolution 1 --sensor paper --reps 1 "
                                  "--planners dynamic-q --instructions 1 --json " + (dir / "f.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(test::read_file(dir / "f.json"));
  const auto& run = doc["planners"][0]["runs"][0];
  ASSERT_TRUE(run.contains("instructions"));
  EXPECT_GT(run["plans"].size(), 1u) << "the mission replans as it sees the world";
  EXPECT_EQ(run["instructions"]["per_plan"].size(), run["plan_cpu_ms"]["jobs"]);
  EXPECT_TRUE(run["instructions"]["same_result"].get<bool>());
  for (const auto& count : run["instructions"]["per_plan"]) EXPECT_GT(count.get<long long>(), 0);
}

// Without valgrind, or with a count out of range: one line and exit 2.
TEST(BenchUnderValgrind, RefusesWithOneLineWhatItCannotCount) {
  test::expect_one_line_refusal("env PATH=/nonexistent " + kSim + " bench --quiet --reps 1 --planners astar --instructions 1",
                                "needs valgrind");
  test::expect_one_line_refusal(kSim + " bench --quiet --reps 1 --planners astar --instructions -1", "--instructions");
  test::expect_one_line_refusal(kSim + " bench --quiet --reps 1 --planners astar --instructions 1001", "--instructions");
}

}  // namespace dqp::sim
