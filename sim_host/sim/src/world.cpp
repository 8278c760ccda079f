#include <dqp/sim/world.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include <dqp/sim/builtin_worlds.hpp>
#include <dqp/host/input_error.hpp>
#include <dqp/sim/map_io.hpp>

namespace dqp::sim {

namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& origin, const std::string& what) { throw host::InputError(origin + ": " + what); }

double number(const json& v, const std::string& origin, const std::string& field) {
  if (!v.is_number()) fail(origin, "field '" + field + "' must be a number");
  const double d = v.get<double>();
  // No world is bigger than the raster limit (409.6 m at 0.1 m); a bound on
  // every coordinate keeps differences of them finite.
  if (!(std::fabs(d) <= kMaxWorldCoordinate))
    fail(origin, "field '" + field + "' must be a finite number within +-1e6 m");
  return d;
}

std::vector<double> numbers(const json& v, std::size_t n, const std::string& origin, const std::string& field) {
  if (!v.is_array() || v.size() != n) fail(origin, "field '" + field + "' must be an array of " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(number(v[i], origin, field + "[" + std::to_string(i) + "]"));
  return out;
}

// Squared distance from point (px, py) to the segment (ax, ay)-(bx, by).
double segment_sqdist(double px, double py, double ax, double ay, double bx, double by) {
  const double vx = bx - ax, vy = by - ay;
  const double len2 = vx * vx + vy * vy;
  double t = len2 > 0 ? ((px - ax) * vx + (py - ay) * vy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const double dx = ax + t * vx - px, dy = ay + t * vy - py;
  return dx * dx + dy * dy;
}

// Squared distance from a segment to an axis-aligned square [x0,x0+s] x [y0,y0+s].
double segment_box_sqdist(const Wall& w, double x0, double y0, double s) {
  // The square's corners to the segment, and the segment's ends to the square,
  // cover every case except a crossing, which distance 0 catches below.
  auto box_d2 = [&](double px, double py) {
    const double dx = px < x0 ? x0 - px : (px > x0 + s ? px - x0 - s : 0.0);
    const double dy = py < y0 ? y0 - py : (py > y0 + s ? py - y0 - s : 0.0);
    return dx * dx + dy * dy;
  };
  double best = std::min(box_d2(w.x0, w.y0), box_d2(w.x1, w.y1));
  const double cx[4] = {x0, x0 + s, x0, x0 + s}, cy[4] = {y0, y0, y0 + s, y0 + s};
  for (int i = 0; i < 4; ++i) best = std::min(best, segment_sqdist(cx[i], cy[i], w.x0, w.y0, w.x1, w.y1));
  // Does the segment cross the square? Sample-free test: clip it (Liang-Barsky).
  double t0 = 0.0, t1 = 1.0;
  const double dx = w.x1 - w.x0, dy = w.y1 - w.y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {w.x0 - x0, x0 + s - w.x0, w.y0 - y0, y0 + s - w.y0};
  bool crosses = true;
  for (int i = 0; i < 4 && crosses; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) crosses = false;
    } else {
      const double t = q[i] / p[i];
      if (p[i] < 0.0) t0 = std::max(t0, t);
      else t1 = std::min(t1, t);
      if (t0 > t1) crosses = false;
    }
  }
  return crosses ? 0.0 : best;
}

json parse_object(const std::string& text, const std::string& origin) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {  // a syntax error, or a number out of double's range (1e999)
    fail(origin, std::string("not valid JSON (") + e.what() + ")");
  }
  if (!doc.is_object()) fail(origin, "top level must be an object");
  return doc;
}

// A world that names a base: the base's fields, extended by its own (the
// shape lists appended, anything else replaced). A base has no base.
json with_base(json doc, const std::string& origin) {
  if (!doc.contains("base")) return doc;
  if (!doc["base"].is_string()) fail(origin, "field 'base' must be the name of a built-in world");
  const std::string name = doc["base"].get<std::string>();
  const BuiltinWorld* base = nullptr;
  for (const BuiltinWorld& b : builtin_worlds())
    if (name == b.name) base = &b;
  if (base == nullptr) fail(origin, "field 'base': no built-in world '" + name + "'");
  json merged = parse_object(base->json, std::string("built-in world ") + base->name);
  if (merged.contains("base")) fail(origin, "field 'base': built-in world '" + name + "' has a base itself");
  doc.erase("base");
  for (auto& [key, value] : doc.items()) {
    const bool list = key == "walls" || key == "trees" || key == "movers";
    if (list && value.is_array() && merged.contains(key) && merged[key].is_array())
      for (const json& item : value) merged[key].push_back(item);
    else
      merged[key] = value;
  }
  return merged;
}

// Bounds that keep a simulation of movers finite and cheap: every beam of
// every scan is tested against every mover.
constexpr std::size_t kMaxMovers = 1000, kMaxMoverWaypoints = 1000;
constexpr double kMaxMoverSpeed = 100.0, kMaxMoverSize = 100.0;

double positive(const json& v, double most, const std::string& origin, const std::string& field) {
  const double d = number(v, origin, field);
  if (!(d > 0.0 && d <= most)) fail(origin, "field '" + field + "' must be above 0 and at most " + std::to_string(static_cast<int>(most)));
  return d;
}

Mover parse_mover(const json& v, const std::string& origin, const std::string& field) {
  if (!v.is_object()) fail(origin, "field '" + field + "' must be an object");
  for (auto item = v.begin(); item != v.end(); ++item) {
    static const char* known[] = {"kind", "shape", "radius", "size", "path", "mode", "speed", "start", "stop"};
    const std::string& key = item.key();
    if (std::find_if(std::begin(known), std::end(known), [&key](const char* k) { return key == k; }) == std::end(known))
      fail(origin, "field '" + field + "." + key + "' is not a mover field (kind, shape, radius, size, path, mode, speed, start, stop)");
  }
  Mover m;
  auto text = [&](const char* key, std::initializer_list<const char*> allowed) -> std::string {
    if (!v.contains(key)) return *allowed.begin();
    const std::string f = field + "." + key;
    if (!v[key].is_string()) fail(origin, "field '" + f + "' must be a string");
    const std::string s = v[key].get<std::string>();
    if (allowed.size() > 1 && std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      fail(origin, "field '" + f + "' must be one of " + list);
    }
    return s;
  };
  m.kind = text("kind", {"mover"});
  if (m.kind.empty() || m.kind.size() > 40) fail(origin, "field '" + field + ".kind' must be 1 to 40 characters");
  const std::string shape = text("shape", {"disc", "box"});
  const std::string mode = text("mode", {"loop", "bounce", "once"});
  m.mode = mode == "loop" ? MoverPathMode::kLoop : mode == "bounce" ? MoverPathMode::kBounce : MoverPathMode::kOnce;
  if (shape == "disc") {
    if (v.contains("size")) fail(origin, "field '" + field + ".size' is for a box; a disc has a radius");
    if (v.contains("radius")) m.radius = positive(v["radius"], kMaxMoverSize, origin, field + ".radius");
  } else {
    m.shape = MoverShape::kBox;
    if (v.contains("radius")) fail(origin, "field '" + field + ".radius' is for a disc; a box has a size");
    if (!v.contains("size")) fail(origin, "field '" + field + "': a box needs 'size' [width, depth]");
    const auto size = numbers(v["size"], 2, origin, field + ".size");
    for (int k = 0; k < 2; ++k)
      if (!(size[k] > 0.0 && size[k] <= kMaxMoverSize)) fail(origin, "field '" + field + ".size' must be above 0 and at most 100");
    m.half_size = Vec2(0.5 * size[0], 0.5 * size[1]);
  }
  if (!v.contains("path") || !v["path"].is_array() || v["path"].empty() || v["path"].size() > kMaxMoverWaypoints)
    fail(origin, "field '" + field + ".path' must be an array of 1 to 1000 waypoints [x, y]");
  for (std::size_t i = 0; i < v["path"].size(); ++i) {
    const auto p = numbers(v["path"][i], 2, origin, field + ".path[" + std::to_string(i) + "]");
    m.path.emplace_back(p[0], p[1]);
  }
  if (v.contains("speed")) m.speed = positive(v["speed"], kMaxMoverSpeed, origin, field + ".speed");
  if (v.contains("start")) m.start_s = number(v["start"], origin, field + ".start");
  if (v.contains("stop")) m.stop_s = number(v["stop"], origin, field + ".stop");
  if (!(m.stop_s >= m.start_s)) fail(origin, "field '" + field + ".stop' must not be before its start");
  return m;
}

}  // namespace

World parse_world_json(const std::string& text, const std::string& origin) {
  const json doc = with_base(parse_object(text, origin), origin);
  World w;
  w.name = origin;
  if (doc.contains("name")) {
    if (!doc["name"].is_string()) fail(origin, "field 'name' must be a string");
    w.name = doc["name"].get<std::string>();
  }
  if (!doc.contains("size")) fail(origin, "missing field 'size'");
  const auto size = numbers(doc["size"], 2, origin, "size");
  w.size_x = size[0];
  w.size_y = size[1];
  if (!(w.size_x > 0 && w.size_y > 0)) fail(origin, "field 'size' must be positive");
  if (doc.contains("wall_thickness")) w.wall_thickness = number(doc["wall_thickness"], origin, "wall_thickness");
  if (!(w.wall_thickness > 0)) fail(origin, "field 'wall_thickness' must be positive");
  if (doc.contains("border")) {
    if (!doc["border"].is_boolean()) fail(origin, "field 'border' must be true or false");
    w.border = doc["border"].get<bool>();
  }
  if (doc.contains("walls")) {
    if (!doc["walls"].is_array()) fail(origin, "field 'walls' must be an array");
    for (std::size_t i = 0; i < doc["walls"].size(); ++i) {
      const auto v = numbers(doc["walls"][i], 4, origin, "walls[" + std::to_string(i) + "]");
      w.walls.push_back({v[0], v[1], v[2], v[3]});
    }
  }
  if (doc.contains("trees")) {
    if (!doc["trees"].is_array()) fail(origin, "field 'trees' must be an array");
    for (std::size_t i = 0; i < doc["trees"].size(); ++i) {
      const auto v = numbers(doc["trees"][i], 3, origin, "trees[" + std::to_string(i) + "]");
      if (!(v[2] > 0)) fail(origin, "trees[" + std::to_string(i) + "] radius must be positive");
      w.trees.push_back({v[0], v[1], v[2]});
    }
  }
  if (doc.contains("movers")) {
    if (!doc["movers"].is_array() || doc["movers"].size() > kMaxMovers)
      fail(origin, "field 'movers' must be an array of at most 1000 movers");
    for (std::size_t i = 0; i < doc["movers"].size(); ++i)
      w.movers.push_back(parse_mover(doc["movers"][i], origin, "movers[" + std::to_string(i) + "]"));
  }
  for (const char* key : {"start", "goal"}) {
    if (!doc.contains(key)) continue;
    const auto v = numbers(doc[key], 2, origin, key);
    (std::string(key) == "start" ? w.start : w.goal) = Vec3(v[0], v[1], 0.0);
  }
  return w;
}

namespace {

// Shapes are drawn through their bounding boxes, clipped to the world in
// floating point (a coordinate of 1e300 overflows no integer); a long wall is
// drawn in pieces of at most a metre, so a diagonal wall costs its length, not
// the square it spans. The work is counted before drawing.
class Rasteriser {
 public:
  Rasteriser(const World& world, double pixel, int width, int height)
      : world_(world), pixel_(pixel), width_(width), height_(height), half_(0.5 * world.wall_thickness), walls_(world.walls) {
    if (!world.border) return;
    walls_.push_back({0, 0, world.size_x, 0});
    walls_.push_back({world.size_x, 0, world.size_x, world.size_y});
    walls_.push_back({world.size_x, world.size_y, 0, world.size_y});
    walls_.push_back({0, world.size_y, 0, 0});
  }

  // Pixel tests the drawing would make, counted up to just past `limit`.
  double work(double limit) const {
    double work = 0.0;
    for_each_piece([&](const Wall&, const Box& box) { work += box.pixels(); }, [&] { return work <= limit; });
    for (const Tree& t : world_.trees) work += tree_box(t).pixels();
    return work;
  }

  // A pixel touches a wall when its square comes within half the thickness of
  // the wall's centre line; strictly closer, so a wall ending exactly on a
  // pixel edge does not spill into the next pixel. (Each piece tests against
  // its whole wall: the pieces only bound the pixels looked at.)
  void draw(TruthMap& truth) const {
    for_each_piece(
        [&](const Wall& w, const Box& box) {
          mark(truth, box, [&](double x, double y) { return segment_box_sqdist(w, x, y, pixel_) < half_ * half_ - 1e-12; });
        },
        [] { return true; });
    for (const Tree& t : world_.trees) {
      mark(truth, tree_box(t), [&](double x, double y) {
        const double dx = t.x < x ? x - t.x : (t.x > x + pixel_ ? t.x - x - pixel_ : 0.0);
        const double dy = t.y < y ? y - t.y : (t.y > y + pixel_ ? t.y - y - pixel_ : 0.0);
        return dx * dx + dy * dy < t.radius * t.radius - 1e-12;
      });
    }
  }

 private:
  struct Box {
    int px0, py0, px1, py1;
    double pixels() const { return (px1 - px0 + 1.0) * (py1 - py0 + 1.0); }
  };
  Box box(double x0, double y0, double x1, double y1) const {
    auto clip = [](double v, int n) { return static_cast<int>(std::clamp(v, 0.0, n - 1.0)); };
    return {clip(std::floor(x0 / pixel_) - 1, width_), clip(std::floor(y0 / pixel_) - 1, height_),
            clip(std::ceil(x1 / pixel_) + 1, width_), clip(std::ceil(y1 / pixel_) + 1, height_)};
  }
  Box tree_box(const Tree& t) const { return box(t.x - t.radius, t.y - t.radius, t.x + t.radius, t.y + t.radius); }
  // Calls draw(wall, box) for every piece of every wall, in order, while `go` holds.
  template <class Draw, class Go>
  void for_each_piece(Draw draw, Go go) const {
    for (const Wall& w : walls_) {
      const double n = std::max(1.0, std::min(std::ceil(std::hypot(w.x1 - w.x0, w.y1 - w.y0)), kMaxRasterWork));
      for (double k = 0; k < n && go(); ++k) {
        const double t0 = k / n, t1 = (k + 1) / n;
        const double ax = w.x0 + (w.x1 - w.x0) * t0, ay = w.y0 + (w.y1 - w.y0) * t0;
        const double bx = w.x0 + (w.x1 - w.x0) * t1, by = w.y0 + (w.y1 - w.y0) * t1;
        draw(w, box(std::min(ax, bx) - half_, std::min(ay, by) - half_, std::max(ax, bx) + half_, std::max(ay, by) + half_));
      }
    }
  }
  template <class Touches>
  void mark(TruthMap& truth, const Box& b, Touches touches) const {
    for (int py = b.py0; py <= b.py1; ++py)
      for (int px = b.px0; px <= b.px1; ++px)
        if (touches(px * pixel_, py * pixel_)) truth.set(px, py, Truth::kOccupied);
  }

  const World& world_;
  double pixel_;
  int width_, height_;
  double half_;
  std::vector<Wall> walls_;
};

}  // namespace

TruthMap rasterise(const World& world, double pixel, const std::string& origin) {
  // Sizes are checked in floating point before anything is allocated.
  const double width_px = std::ceil(world.size_x / pixel - 1e-9), height_px = std::ceil(world.size_y / pixel - 1e-9);
  char what[160];
  std::snprintf(what, sizeof what, "%s: world of %g x %g m at %g m pixels", origin.c_str(), world.size_x, world.size_y, pixel);
  check_truth_size(width_px, height_px, what);
  const int width = static_cast<int>(width_px), height = static_cast<int>(height_px);
  const Rasteriser raster(world, pixel, width, height);
  if (raster.work(kMaxRasterWork) > kMaxRasterWork) {
    char why[256];
    std::snprintf(why, sizeof why,
                  "%s: its walls and trees cover more than %.0f pixel tests at %g m pixels (too many or too large shapes)",
                  origin.c_str(), kMaxRasterWork, pixel);
    throw host::InputError(why);
  }
  TruthMap truth(width, height, pixel, 0.0, 0.0);
  raster.draw(truth);
  return truth;
}

std::vector<std::string> builtin_world_names() {
  std::vector<std::string> names;
  for (const BuiltinWorld& b : builtin_worlds()) names.push_back(b.name);
  return names;
}

MapSource load_map_source(const std::string& spec) {
  for (const BuiltinWorld& b : builtin_worlds()) {
    if (spec == b.name) {
      const World w = parse_world_json(b.json, std::string("built-in world ") + b.name);
      return {spec, rasterise(w, 0.1, spec), w.start, w.goal, w.movers};
    }
  }
  auto ends_with = [&](const char* suffix) {
    const std::string s(suffix);
    return spec.size() >= s.size() && spec.compare(spec.size() - s.size(), s.size(), s) == 0;
  };
  if (ends_with(".yaml") || ends_with(".yml")) return {spec, load_ros_map(spec), {}, {}, {}};
  if (ends_with(".map")) return {spec, load_movingai_map(spec), {}, {}, {}};
  if (ends_with(".json")) {
    const World w = parse_world_json(host::read_input_file(spec, kMaxTextFileBytes), spec);
    return {spec, rasterise(w, 0.1, spec), w.start, w.goal, w.movers};
  }
  std::string known;
  for (const auto& n : builtin_world_names()) known += n + ", ";
  throw host::InputError("unknown world '" + spec + "': expected one of " + known +
                   "or a map file (*.yaml ROS map_server, *.map MovingAI, *.json world)");
}

}  // namespace dqp::sim
