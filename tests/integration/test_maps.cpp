#include <gtest/gtest.h>

#include <dqp/host/input_error.hpp>
#include <dqp/sim/map_io.hpp>
#include "support.hpp"
#include <dqp/sim/world.hpp>

namespace dqp::sim {

using test::temp_dir;
using test::write_file;

namespace {

// 4 x 3 image, row 0 on top: a black pixel at the top-left, grey (unknown)
// at the bottom-right, the rest white.
std::string pgm_p5() {
  std::string s = "P5\n# made by a test\n4 3\n255\n";
  const unsigned char px[12] = {0, 254, 254, 254, 254, 254, 254, 254, 254, 254, 254, 205};
  s.append(reinterpret_cast<const char*>(px), 12);
  return s;
}

std::string yaml(const std::string& image, const std::string& extra = "") {
  return "image: " + image + "\nresolution: 0.5\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n" + extra;
}

}  // namespace

TEST(RosMap, LoadsP5WithOriginResolutionAndTopRowNorth) {
  const auto dir = temp_dir("ros");
  write_file(dir / "m.pgm", pgm_p5());
  write_file(dir / "m.yaml", yaml("m.pgm"));
  const TruthMap t = load_ros_map((dir / "m.yaml").string());
  ASSERT_EQ(t.width(), 4);
  ASSERT_EQ(t.height(), 3);
  EXPECT_DOUBLE_EQ(t.resolution(), 0.5);
  EXPECT_DOUBLE_EQ(t.origin_x(), -1.0);
  EXPECT_DOUBLE_EQ(t.origin_y(), 2.0);
  EXPECT_EQ(t.at(0, 2), Truth::kOccupied);  // image row 0 is the top (north) row
  EXPECT_EQ(t.at(0, 0), Truth::kFree);
  EXPECT_EQ(t.at(3, 0), Truth::kUnknown);   // 205: between the thresholds
  EXPECT_TRUE(t.blocked(-0.9, 3.4));        // world position of pixel (0, 2)
  EXPECT_FALSE(t.blocked(-0.9, 2.1));
}

TEST(RosMap, LoadsAsciiP2AndHonoursNegate) {
  const auto dir = temp_dir("ros2");
  write_file(dir / "a.pgm", "P2\n2 2\n100\n100 0\n0 0\n");
  write_file(dir / "a.yaml", yaml("a.pgm", "").replace(yaml("a.pgm").find("negate: 0"), 9, "negate: 1"));
  const TruthMap t = load_ros_map((dir / "a.yaml").string());
  // negate: bright is occupied.
  EXPECT_EQ(t.at(0, 1), Truth::kOccupied);
  EXPECT_EQ(t.at(1, 1), Truth::kFree);
  EXPECT_EQ(t.at(0, 0), Truth::kFree);
}

TEST(RosMap, BadInputNamesTheFileAndField) {
  const auto dir = temp_dir("ros3");
  write_file(dir / "m.pgm", pgm_p5());
  auto expect_error = [&](const std::string& yaml_text, const std::string& needle) {
    write_file(dir / "bad.yaml", yaml_text);
    try {
      load_ros_map((dir / "bad.yaml").string());
      FAIL() << "no error for " << needle;
    } catch (const host::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("image: m.pgm\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n", "resolution");
  expect_error(yaml("m.pgm", "").replace(yaml("m.pgm").find("0.0]"), 4, "0.3]"), "yaw");
  expect_error(yaml("missing.pgm"), "missing.pgm");
  expect_error("image: [unclosed\n", "YAML");
  write_file(dir / "trunc.pgm", "P5\n4 3\n255\nab");
  expect_error(yaml("trunc.pgm"), "truncated");
  write_file(dir / "png.pgm", "\x89PNG....");
  expect_error(yaml("png.pgm"), "not a PGM");
}

TEST(MovingAi, PassableCharactersAndOrientation) {
  const auto dir = temp_dir("mai");
  write_file(dir / "m.map", "type octile\nheight 3\nwidth 4\nmap\n@...\n.TG.\nS..W\n");
  const TruthMap t = load_movingai_map((dir / "m.map").string());
  ASSERT_EQ(t.width(), 4);
  ASSERT_EQ(t.height(), 3);
  EXPECT_DOUBLE_EQ(t.resolution(), 1.0);
  EXPECT_EQ(t.at(0, 2), Truth::kOccupied);  // '@' on the first (top) row
  EXPECT_EQ(t.at(1, 1), Truth::kOccupied);  // 'T'
  EXPECT_EQ(t.at(2, 1), Truth::kFree);      // 'G'
  EXPECT_EQ(t.at(0, 0), Truth::kFree);      // 'S'
  EXPECT_EQ(t.at(3, 0), Truth::kOccupied);  // 'W'
}

TEST(MovingAi, RejectsRowsThatDisagreeWithTheHeader) {
  const auto dir = temp_dir("mai2");
  write_file(dir / "short.map", "type octile\nheight 3\nwidth 4\nmap\n....\n...\n....\n");
  EXPECT_THROW(load_movingai_map((dir / "short.map").string()), host::InputError);
  write_file(dir / "few.map", "type octile\nheight 3\nwidth 4\nmap\n....\n");
  EXPECT_THROW(load_movingai_map((dir / "few.map").string()), host::InputError);
  write_file(dir / "nohead.map", "....\n");
  EXPECT_THROW(load_movingai_map((dir / "nohead.map").string()), host::InputError);
}

TEST(PlanningGrid, CellIsOccupiedWhenAnyPixelIsAndCapacityIsChecked) {
  TruthMap t(40, 20, 0.1, 0.0, 0.0);  // 4 m x 2 m
  t.set(12, 5, Truth::kOccupied);     // pixel [1.2, 1.3] x [0.5, 0.6]
  t.set(39, 19, Truth::kUnknown);
  auto grid = std::make_unique<GridMap>();
  t.to_grid(1.0, SafetyParams{}, *grid);
  EXPECT_EQ(grid->geometry().nx, 4);
  EXPECT_EQ(grid->geometry().ny, 2);
  EXPECT_EQ(grid->state(grid->index({1, 0, 0})), CellState::kOccupied);
  EXPECT_EQ(grid->state(grid->index({3, 1, 0})), CellState::kUnknown);
  EXPECT_EQ(grid->state(grid->index({0, 0, 0})), CellState::kFree);
  EXPECT_EQ(grid->occupied_count(), 1);
  TruthMap big(3000, 3000, 0.1, 0.0, 0.0);
  EXPECT_THROW(big.to_grid(0.25, SafetyParams{}, *grid), host::InputError);
}

TEST(PlanningGrid, PixelOnACellEdgeMarksBothCells) {
  TruthMap t(20, 10, 0.1, 0.0, 0.0);
  auto grid = std::make_unique<GridMap>();
  // A 0.25 m grid: pixel [0.2, 0.3] straddles the cell edge at 0.25.
  t.set(2, 0, Truth::kOccupied);
  t.to_grid(0.25, SafetyParams{}, *grid);
  EXPECT_EQ(grid->state(grid->index({0, 0, 0})), CellState::kOccupied);
  EXPECT_EQ(grid->state(grid->index({1, 0, 0})), CellState::kOccupied);
  EXPECT_EQ(grid->state(grid->index({2, 0, 0})), CellState::kFree);
}

}  // namespace dqp::sim
