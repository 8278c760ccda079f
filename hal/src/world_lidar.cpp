#include <dqp/hal/world_lidar.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace dqp::hal {

namespace {

// "key: value" of one YAML line, value trimmed; false for another key.
bool value_of(const char* line, const char* key, const char*& value) {
  const std::size_t n = std::strlen(key);
  if (std::strncmp(line, key, n) != 0 || line[n] != ':') return false;
  value = line + n + 1;
  while (*value == ' ' || *value == '\t' || *value == '"' || *value == '\'') ++value;
  return true;
}

void trim_end(char* s) {
  std::size_t n = std::strlen(s);
  while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == '\r' || s[n - 1] == ' ' || s[n - 1] == '"' || s[n - 1] == '\'')) s[--n] = '\0';
}

// The next whitespace-separated number of a PGM header, skipping comments.
bool pgm_number(std::FILE* f, long& out) {
  int c = std::fgetc(f);
  for (;;) {
    while (c == ' ' || c == '\t' || c == '\n' || c == '\r') c = std::fgetc(f);
    if (c != '#') break;
    while (c != '\n' && c != EOF) c = std::fgetc(f);
  }
  if (c < '0' || c > '9') return false;
  out = 0;
  for (; c >= '0' && c <= '9'; c = std::fgetc(f)) {
    out = out * 10 + (c - '0');
    if (out > 1'000'000) return false;
  }
  return true;  // the one whitespace after the number is consumed
}

}  // namespace

bool RasterWorld::load_ros_map(const char* yaml_path, char* why, int why_size) {
  const auto fail = [&](const char* what) {
    std::snprintf(why, static_cast<std::size_t>(why_size), "%s: %s", yaml_path, what);
    return false;
  };
  std::FILE* f = std::fopen(yaml_path, "r");
  if (f == nullptr) return fail(std::strerror(errno));
  // The image path in path_ (a member: the frames here stay small).
  char line[256];
  path_[0] = '\0';
  bool negate = false, have_resolution = false, have_origin = false;
  double occupied_thresh = 0.65;
  while (std::fgets(line, sizeof line, f) != nullptr) {
    trim_end(line);
    const char* v = nullptr;
    if (value_of(line, "image", v)) std::snprintf(path_, sizeof path_, "%s", v);
    else if (value_of(line, "resolution", v)) have_resolution = std::sscanf(v, "%lf", &resolution_) == 1;
    else if (value_of(line, "origin", v)) have_origin = std::sscanf(v, "[ %lf , %lf", &origin_x_, &origin_y_) == 2;
    else if (value_of(line, "negate", v)) negate = std::atoi(v) != 0;
    else if (value_of(line, "occupied_thresh", v)) occupied_thresh = std::atof(v);
  }
  std::fclose(f);
  if (path_[0] == '\0' || !have_resolution || !have_origin) return fail("not a ROS map (needs image, resolution and origin)");
  // Bounds that keep every ray's steps and pixel indices finite and small
  // (a NaN or huge origin would make them undefined).
  if (!(resolution_ >= 0.01 && resolution_ <= 100.0)) return fail("resolution not in [0.01, 100] m");
  if (!(std::fabs(origin_x_) <= 1e6 && std::fabs(origin_y_) <= 1e6)) return fail("origin not within 1e6 m");
  if (!(occupied_thresh >= 0.0 && occupied_thresh <= 1.0)) return fail("occupied_thresh not in [0, 1]");
  // The image is relative to the YAML's folder unless absolute.
  const char* slash = std::strrchr(yaml_path, '/');
  if (path_[0] != '/' && slash != nullptr) {
    // The folder in front of the image's name, in place.
    const std::size_t folder = static_cast<std::size_t>(slash - yaml_path) + 1;
    const std::size_t name = std::strlen(path_);
    if (folder + name >= sizeof path_) return fail("the image's path is too long");
    std::memmove(path_ + folder, path_, name + 1);
    std::memcpy(path_, yaml_path, folder);
  }
  return read_pgm(path_, negate, occupied_thresh, why, why_size);
}

bool RasterWorld::read_pgm(const char* path, bool negate, double occupied_thresh, char* why, int why_size) {
  const auto fail = [&](const char* what) {
    std::snprintf(why, static_cast<std::size_t>(why_size), "%s: %s", path, what);
    return false;
  };
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) return fail(std::strerror(errno));
  long w = 0, h = 0, max = 0;
  const bool header = std::fgetc(f) == 'P' && std::fgetc(f) == '5' && pgm_number(f, w) && pgm_number(f, h) &&
                      pgm_number(f, max) && w > 0 && h > 0 && max > 0 && max < 256;
  if (!header) {
    std::fclose(f);
    return fail("not an 8-bit binary PGM (P5)");
  }
  if (static_cast<std::size_t>(w) * static_cast<std::size_t>(h) > capacity_bits_) {
    std::fclose(f);
    char what[160];
    std::snprintf(what, sizeof what, "%ld x %ld pixels, more than the %zu this board holds (max_world_pixels)", w, h, capacity_bits_);
    return fail(what);
  }
  width_ = static_cast<int>(w);
  height_ = static_cast<int>(h);
  std::memset(bits_, 0, (capacity_bits_ + 7) / 8);
  std::uint8_t row[256];
  for (int r = 0; r < height_; ++r) {
    // PGM rows run top (north) to bottom; pixel row py counts from the south.
    const int py = height_ - 1 - r;
    for (int x0 = 0; x0 < width_; x0 += static_cast<int>(sizeof row)) {
      const int n = std::min<int>(width_ - x0, sizeof row);
      if (std::fread(row, 1, static_cast<std::size_t>(n), f) != static_cast<std::size_t>(n)) {
        std::fclose(f);
        return fail("ends before its last row");
      }
      for (int i = 0; i < n; ++i) {
        const double v = row[i] / static_cast<double>(max);
        if ((negate ? v : 1.0 - v) > occupied_thresh) {
          const std::size_t bit = static_cast<std::size_t>(py) * width_ + x0 + i;
          bits_[bit / 8] |= static_cast<std::uint8_t>(1u << (bit % 8));
        }
      }
    }
  }
  std::fclose(f);
  return true;
}

bool RasterWorld::occupied(int px, int py) const {
  if (px < 0 || py < 0 || px >= width_ || py >= height_) return false;
  const std::size_t bit = static_cast<std::size_t>(py) * width_ + px;
  return (bits_[bit / 8] >> (bit % 8)) & 1u;
}

double RasterWorld::cast(double x, double y, double angle, double max_range) const {
  // Steps of a quarter pixel: no pixel's corner is stepped over by more than that.
  const double step = 0.25 * resolution_;
  const double dx = std::cos(angle) * step, dy = std::sin(angle) * step;
  const int steps = static_cast<int>(max_range / step);
  double px = (x - origin_x_) / resolution_, py = (y - origin_y_) / resolution_;
  for (int k = 1; k <= steps; ++k) {
    px += dx / resolution_;
    py += dy / resolution_;
    if (occupied(static_cast<int>(std::floor(px)), static_cast<int>(std::floor(py)))) return k * step;
  }
  return max_range;
}

WorldLidar::WorldLidar(const RasterWorld& world, int beams, double range_max_m, double rate_hz)
    : world_(world), beams_(std::clamp(beams, 1, Scan::kMaxBeams)), range_max_(range_max_m), period_(1.0 / rate_hz) {}

bool WorldLidar::pump(double now_s, const protocol::VehicleState* latest) {
  if (latest == nullptr || now_s < next_at_) return false;
  next_at_ = now_s + period_;
  const double increment = 2.0 * M_PI / beams_;
  for (int i = 0; i < beams_; ++i)
    ranges_[i] = static_cast<float>(world_.cast(latest->position.x(), latest->position.y(), latest->yaw + i * increment, range_max_));
  return true;
}

void WorldLidar::take(Scan& scan) const { fill_full_circle(scan, ranges_, beams_, range_max_); }

}  // namespace dqp::hal
