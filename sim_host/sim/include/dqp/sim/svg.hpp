#pragma once
// Minimal SVG writer for the pictures dqp-sim draws (no extra dependency).
// World coordinates are metres, y north; the writer flips y for the screen.
#include <sstream>
#include <string>
#include <vector>

#include <dqp/geometry.hpp>
#include <dqp/map/grid_map.hpp>
#include <dqp/sim/truth_map.hpp>

namespace dqp::sim {

class Svg {
 public:
  // A canvas of total_width x total_height pixels.
  Svg(double total_width, double total_height);

  // A panel showing the world box [x0, x0+w] x [y0, y0+h] at `scale` px/m with
  // its top-left corner at (left, top) pixels.
  struct Frame {
    double left, top, scale, x0, y0, h;
    double px(double x) const { return left + (x - x0) * scale; }
    double py(double y) const { return top + (y0 + h - y) * scale; }
  };

  void rect(double x, double y, double w, double h, const std::string& fill, const std::string& extra = "");
  void world_rect(const Frame& f, double x, double y, double w, double h, const std::string& fill);
  void polyline(const Frame& f, const std::vector<Vec3>& pts, const std::string& stroke, double width,
                const std::string& extra = "");
  void circle(const Frame& f, const Vec3& c, double radius_px, const std::string& fill, const std::string& extra = "");
  void cross(const Frame& f, const Vec3& c, double size_px, const std::string& stroke);
  void text(double x, double y, const std::string& s, double size = 12, const std::string& extra = "");
  void raw(const std::string& element) { body_ << element << "\n"; }

  // Map layers: truth (grey), planning grid occupied / inflation / risk zone / unknown.
  void truth_layer(const Frame& f, const TruthMap& truth, const std::string& fill);
  void grid_layers(const Frame& f, const GridMap& grid);
  // The frame's border and its axes in world coordinates: ticks every 1, 2 or
  // 5 x 10^k m along x (east, below) and y (north, left), labelled in metres.
  // Needs some 45 px left of the frame and 30 px below it.
  void axes(const Frame& f, double width_m, double height_m);
  // A box with a legend entry per (colour, label).
  void legend(double x, double y, const std::vector<std::pair<std::string, std::string>>& entries);

  std::string str() const;
  void write(const std::string& path) const;

 private:
  double width_, height_;
  std::ostringstream body_;
};

std::vector<Vec3> to_points(const Polyline& p);

}  // namespace dqp::sim
