#include <dqp/sim/svg.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>

#include <dqp/host/input_error.hpp>
#include <dqp/sim/outputs.hpp>

namespace dqp::sim {

Svg::Svg(double total_width, double total_height) : width_(total_width), height_(total_height) {
  body_ << std::fixed << std::setprecision(2);
}

void Svg::rect(double x, double y, double w, double h, const std::string& fill, const std::string& extra) {
  body_ << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << w << "\" height=\"" << h << "\" fill=\"" << fill
        << "\" " << extra << "/>\n";
}

void Svg::world_rect(const Frame& f, double x, double y, double w, double h, const std::string& fill) {
  rect(f.px(x), f.py(y + h), w * f.scale, h * f.scale, fill, "shape-rendering=\"crispEdges\"");
}

void Svg::polyline(const Frame& f, const std::vector<Vec3>& pts, const std::string& stroke, double width,
                   const std::string& extra) {
  if (pts.size() < 2) return;
  body_ << "<polyline fill=\"none\" stroke=\"" << stroke << "\" stroke-width=\"" << width
        << "\" stroke-linejoin=\"round\" " << extra << " points=\"";
  for (const Vec3& p : pts) body_ << f.px(p.x()) << "," << f.py(p.y()) << " ";
  body_ << "\"/>\n";
}

void Svg::circle(const Frame& f, const Vec3& c, double radius_px, const std::string& fill, const std::string& extra) {
  body_ << "<circle cx=\"" << f.px(c.x()) << "\" cy=\"" << f.py(c.y()) << "\" r=\"" << radius_px << "\" fill=\"" << fill
        << "\" " << extra << "/>\n";
}

void Svg::cross(const Frame& f, const Vec3& c, double s, const std::string& stroke) {
  const double x = f.px(c.x()), y = f.py(c.y());
  body_ << "<path d=\"M" << x - s << "," << y - s << " L" << x + s << "," << y + s << " M" << x - s << "," << y + s
        << " L" << x + s << "," << y - s << "\" stroke=\"" << stroke << "\" stroke-width=\"3\"/>\n";
}

void Svg::text(double x, double y, const std::string& s, double size, const std::string& extra) {
  std::string escaped;
  for (char c : s) {
    if (c == '<') escaped += "&lt;";
    else if (c == '>') escaped += "&gt;";
    else if (c == '&') escaped += "&amp;";
    else escaped += c;
  }
  body_ << "<text x=\"" << x << "\" y=\"" << y << "\" font-family=\"sans-serif\" font-size=\"" << size << "\" "
        << extra << ">" << escaped << "</text>\n";
}

void Svg::truth_layer(const Frame& f, const TruthMap& truth, const std::string& fill) {
  // One rectangle per horizontal run of occupied pixels keeps the file small.
  const double r = truth.resolution();
  for (int py = 0; py < truth.height(); ++py) {
    int px = 0;
    while (px < truth.width()) {
      if (truth.at(px, py) != Truth::kOccupied) {
        ++px;
        continue;
      }
      const int run_start = px;
      while (px < truth.width() && truth.at(px, py) == Truth::kOccupied) ++px;
      world_rect(f, truth.origin_x() + run_start * r, truth.origin_y() + py * r, (px - run_start) * r, r, fill);
    }
  }
}

void Svg::grid_layers(const Frame& f, const GridMap& grid) {
  const GridGeometry& g = grid.geometry();
  auto colour = [&](int i) -> const char* {
    if (grid.state(i) == CellState::kOccupied) return "#303030";
    if (grid.forbidden(i)) return "#f2a0a0";
    if (grid.risky(i)) return "#fbe3a0";
    if (grid.state(i) == CellState::kUnknown) return "#d8d8e8";
    return nullptr;
  };
  for (int y = 0; y < g.ny; ++y) {
    int x = 0;
    while (x < g.nx) {
      const char* c = colour(grid.index({x, y, 0}));
      if (c == nullptr) {
        ++x;
        continue;
      }
      const int run_start = x;
      while (x < g.nx && colour(grid.index({x, y, 0})) == c) ++x;
      world_rect(f, g.origin.x() + run_start * g.resolution, g.origin.y() + y * g.resolution,
                 (x - run_start) * g.resolution, g.resolution, c);
    }
  }
}

void Svg::axes(const Frame& f, double width_m, double height_m) {
  const double span = std::max(width_m, height_m);
  double step = std::pow(10.0, std::floor(std::log10(std::max(span, 1e-3) / 6)));
  if (span / step > 30) step *= 5;
  else if (span / step > 12) step *= 2;
  const double left = f.px(f.x0), right = f.px(f.x0 + width_m), top = f.py(f.y0 + height_m), bottom = f.py(f.y0);
  rect(left, top, right - left, bottom - top, "none", "stroke=\"#666\" stroke-width=\"1\"");
  char label[32];
  auto tick_label = [&](double v) {
    std::snprintf(label, sizeof label, "%g", std::fabs(v) < step * 1e-6 ? 0.0 : v);
    return std::string(label);
  };
  for (double v = std::ceil(f.x0 / step - 1e-9) * step; v <= f.x0 + width_m + step * 1e-6; v += step) {
    raw("<line x1=\"" + std::to_string(f.px(v)) + "\" y1=\"" + std::to_string(bottom) + "\" x2=\"" + std::to_string(f.px(v)) +
        "\" y2=\"" + std::to_string(bottom + 5) + "\" stroke=\"#666\"/>");
    text(f.px(v), bottom + 16, tick_label(v), 10, "text-anchor=\"middle\" fill=\"#444\"");
  }
  for (double v = std::ceil(f.y0 / step - 1e-9) * step; v <= f.y0 + height_m + step * 1e-6; v += step) {
    raw("<line x1=\"" + std::to_string(left - 5) + "\" y1=\"" + std::to_string(f.py(v)) + "\" x2=\"" + std::to_string(left) +
        "\" y2=\"" + std::to_string(f.py(v)) + "\" stroke=\"#666\"/>");
    text(left - 7, f.py(v) + 3.5, tick_label(v), 10, "text-anchor=\"end\" fill=\"#444\"");
  }
  text(right, bottom + 28, "x (east), m", 10, "text-anchor=\"end\" fill=\"#444\"");
  const double mid = 0.5 * (top + bottom);
  char turn[64];
  std::snprintf(turn, sizeof turn, "transform=\"rotate(-90 %.1f %.1f)\" ", left - 38, mid);
  text(left - 38, mid, "y (north), m", 10, std::string(turn) + "text-anchor=\"middle\" fill=\"#444\"");
}

void Svg::legend(double x, double y, const std::vector<std::pair<std::string, std::string>>& entries) {
  double yy = y;
  for (const auto& [colour, label] : entries) {
    rect(x, yy - 10, 14, 10, colour);
    text(x + 20, yy, label, 12);
    yy += 16;
  }
}

std::string Svg::str() const {
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width_ << "\" height=\"" << height_
      << "\" viewBox=\"0 0 " << width_ << " " << height_ << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << body_.str() << "</svg>\n";
  return out.str();
}

void Svg::write(const std::string& path) const {
  std::ofstream out(path);
  if (!out) throw host::InputError(path + ": cannot write file");
  out << str();
  finish_output(out, path);
}

std::vector<Vec3> to_points(const Polyline& p) { return {p.begin(), p.end()}; }

}  // namespace dqp::sim
