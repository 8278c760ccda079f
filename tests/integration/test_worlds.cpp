#include <gtest/gtest.h>

#include <cmath>

#include <dqp/planners/planning.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/sim/world.hpp>

namespace dqp::sim {

TEST(Worlds, BuiltInWorldsCarryThePapersGeometry) {
  const MapSource indoor = load_map_source("indoor");
  EXPECT_DOUBLE_EQ(indoor.truth.size_x(), 30.0);
  EXPECT_DOUBLE_EQ(indoor.truth.size_y(), 30.0);
  ASSERT_TRUE(indoor.start && indoor.goal);
  EXPECT_TRUE(indoor.start->isApprox(Vec3(2, 2, 0)));
  EXPECT_TRUE(indoor.goal->isApprox(Vec3(25, 18, 0)));  // Plannie's goal (NOTES.md)
  // The wall x = 15 from y = 1 to 13, 0.2 m thick, and the free space beside it.
  EXPECT_TRUE(indoor.truth.blocked(15.05, 7.0));
  EXPECT_FALSE(indoor.truth.blocked(15.25, 7.0));
  EXPECT_FALSE(indoor.truth.blocked(15.05, 13.25));
  EXPECT_TRUE(indoor.truth.blocked(0.05, 10.0));  // border

  const MapSource outdoor = load_map_source("outdoor");
  EXPECT_DOUBLE_EQ(outdoor.truth.size_x(), 40.0);
  EXPECT_TRUE(outdoor.goal->isApprox(Vec3(36, 32, 0)));
  EXPECT_TRUE(outdoor.truth.blocked(5.0, 5.0));    // a trunk centre
  EXPECT_TRUE(outdoor.truth.blocked(5.45, 5.0));   // inside its 0.5 m radius
  EXPECT_FALSE(outdoor.truth.blocked(5.65, 5.0));
  EXPECT_NEAR(outdoor.truth.clearance(6.0, 5.0, 5.0), 0.5, 0.1);
}

TEST(Worlds, JsonErrorsNameTheField) {
  auto message = [](const std::string& text) {
    try {
      parse_world_json(text, "w.json");
    } catch (const host::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(message("{}").find("'size'"), std::string::npos);
  EXPECT_NE(message(R"({"size": [10]})").find("'size'"), std::string::npos);
  EXPECT_NE(message(R"({"size": [10, 10], "walls": [[1, 2, 3]]})").find("walls[0]"), std::string::npos);
  EXPECT_NE(message(R"({"size": [10, 10], "trees": [[1, 2, -1]]})").find("trees[0]"), std::string::npos);
  EXPECT_NE(message(R"({"size": [10, 10], "start": "here"})").find("'start'"), std::string::npos);
  EXPECT_NE(message(R"({"size": [10, -1]})").find("positive"), std::string::npos);
}

TEST(Worlds, UnknownWorldListsTheChoices) {
  try {
    load_map_source("atlantis");
    FAIL();
  } catch (const host::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("indoor"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("*.yaml"), std::string::npos);
  }
}

// The paper's worlds with the map known: dynamic Q-planning is collision-free
// against the truth and within 5% of the shortest collision-free length for a
// 0.4 m robot (NOTES.md: indoor 34.44 m, outdoor 45.55 m, measured
// independently on a 0.1 m raster).
class PaperWorld : public ::testing::TestWithParam<std::tuple<const char*, double>> {};

TEST_P(PaperWorld, DynamicQIsCollisionFreeAndNearTheShortestLength) {
  const auto [name, shortest] = GetParam();
  const MapSource src = load_map_source(name);
  auto grid = std::make_unique<GridMap>();
  src.truth.to_grid(0.25, SafetyParams{}, *grid);
  auto planners = std::make_unique<PlannerSet>();
  planners->q.params() = QParams::recommended();
  auto out = std::make_unique<PlanOutput>();
  for (std::uint64_t seed : {1u, 2u}) {
    planners->q.reset();
    ASSERT_EQ(plan_path(planners->q, planners->refiner, *grid, *src.start, *src.goal, seed, {}, *out), Status::kOk);
    double min_clear = 1e9;
    for (const auto& s : out->trajectory) min_clear = std::min(min_clear, src.truth.clearance(s.position.x(), s.position.y(), 5));
    EXPECT_GE(min_clear, 0.4) << name << " seed " << seed;
    EXPECT_LE(out->report.path_length_m, shortest * 1.05) << name << " seed " << seed;
    EXPECT_GE(out->report.path_length_m, shortest * 0.99) << name << " seed " << seed;  // cannot beat the optimum
  }
}

INSTANTIATE_TEST_SUITE_P(Paper, PaperWorld,
                         ::testing::Values(std::make_tuple("indoor", 34.44), std::make_tuple("outdoor", 45.55)));

}  // namespace dqp::sim
