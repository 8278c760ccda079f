#pragma once
// Worlds described by geometry (the paper's indoor and outdoor worlds, or any
// JSON file of the same schema), and every map source the CLIs accept.
#include <optional>
#include <string>
#include <vector>

#include <dqp/geometry.hpp>
#include <dqp/sim/movers.hpp>
#include <dqp/sim/truth_map.hpp>

namespace dqp::sim {

struct Wall {
  double x0, y0, x1, y1;
};
struct Tree {
  double x, y, radius;
};

// Every number of a world file lies within +-kMaxWorldCoordinate metres.
inline constexpr double kMaxWorldCoordinate = 1e6;

// JSON schema (see docs/maps.md): name, size [w, h] (m), wall_thickness (m,
// default 0.2), border (bool), walls [[x0, y0, x1, y1]...], trees [[x, y, r]...],
// optional start [x, y] and goal [x, y], movers [{...}...] (parse_world_json),
// and base: the name of a built-in world whose fields this file extends (its
// walls, trees and movers are added to the base's; any other field replaces
// the base's).
struct World {
  std::string name;
  double size_x = 0.0;
  double size_y = 0.0;
  double wall_thickness = 0.2;
  bool border = false;
  std::vector<Wall> walls;
  std::vector<Tree> trees;
  std::vector<Mover> movers;
  std::optional<Vec3> start;
  std::optional<Vec3> goal;
};

// Throws InputError naming `origin` (a file name) and the field on bad input.
World parse_world_json(const std::string& text, const std::string& origin);
// Rasterised: a pixel is occupied when any part of its square touches a wall
// or a tree. Shapes may lie partly or wholly outside the world (clipped).
// Throws InputError naming `origin` when the raster would exceed
// TruthMap::kMaxPixels or its shapes would take more than kMaxRasterWork
// pixel tests.
inline constexpr double kMaxRasterWork = 5e7;
TruthMap rasterise(const World& world, double pixel = 0.1, const std::string& origin = "world");

// A map to plan or fly in, with the defaults its source offers.
struct MapSource {
  std::string name;        // "indoor", or the file path
  TruthMap truth;
  std::optional<Vec3> start;
  std::optional<Vec3> goal;
  std::vector<Mover> movers;  // a JSON world's; none in other map files
};

// "indoor" / "outdoor" (built in), or a path: *.yaml / *.yml (ROS map_server),
// *.map (MovingAI), *.json (world geometry). Throws InputError.
MapSource load_map_source(const std::string& spec);
std::vector<std::string> builtin_world_names();

}  // namespace dqp::sim
