#pragma once
// A LIDAR the node simulates itself (dqp-node --lidar sim:WORLD.yaml): it
// ray-casts a world file from the vehicle state it receives, for a bench or
// host-in-the-loop run with the bus alone and no sensor. The world is a ROS
// map (map_server's YAML and its PGM: what dqp-sim fly --truth-map writes,
// and what ROS users have); its pixels, one bit each, live in memory the
// caller gives (the board file's max_world_pixels). No noise, no dropouts.
// Allocation-free.
#include <cstddef>
#include <cstdint>

#include <dqp/hal/rplidar_sensor.hpp>

namespace dqp::hal {

class RasterWorld {
 public:
  RasterWorld(std::uint8_t* bits, std::size_t capacity_bytes) : bits_(bits), capacity_bits_(capacity_bytes * 8) {}

  // Reads the YAML (image, resolution, origin, negate, occupied_thresh) and
  // its P5 PGM; a pixel is occupied when its occupancy, (255 - v) / 255 (v /
  // 255 with negate), exceeds occupied_thresh. False with the reason when a
  // file is missing or malformed, a value is out of bounds (resolution
  // 0.01..100 m, origin within 1e6 m, occupied_thresh 0..1, NaN nowhere) or
  // the map is larger than the memory given.
  [[nodiscard]] bool load_ros_map(const char* yaml_path, char* why, int why_size);
  bool occupied(int px, int py) const;
  // Distance from (x, y) along `angle` (radians, counter-clockwise from
  // east) to the first occupied pixel, at most max_range; outside the map
  // nothing is hit.
  double cast(double x, double y, double angle, double max_range) const;
  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }

 private:
  bool read_pgm(const char* path, bool negate, double occupied_thresh, char* why, int why_size);

  std::uint8_t* bits_;
  std::size_t capacity_bits_;
  int width_ = 0, height_ = 0;
  double resolution_ = 1.0, origin_x_ = 0.0, origin_y_ = 0.0;
  char path_[512]{};  // the image's path while loading
};

// The sweeps: `beams` beams counter-clockwise from the vehicle's front,
// `rate_hz` of them a second, each cast at the latest vehicle state.
class WorldLidar final : public SweepSource {
 public:
  WorldLidar(const RasterWorld& world, int beams, double range_max_m, double rate_hz);
  bool pump(double now_s, const protocol::VehicleState* latest) override;
  void take(Scan& scan) const override;
  double sweep_duration_s() const override { return 0.0; }

 private:
  const RasterWorld& world_;
  int beams_;
  double range_max_, period_;
  double next_at_ = 0.0;
  float ranges_[Scan::kMaxBeams]{};
};

}  // namespace dqp::hal
