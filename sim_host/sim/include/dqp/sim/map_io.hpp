#pragma once
// Map files: ROS map_server (YAML + PGM, P5 and P2) and MovingAI (.map).
// Every limit a file is held to is here and in docs/maps.md; a file is
// checked against them before anything it claims is allocated or read.
// Errors throw InputError naming the file and the reason.
#include <cstddef>
#include <string>

#include <dqp/config/option_range.hpp>
#include <dqp/host/input_file.hpp>
#include <dqp/sim/truth_map.hpp>

namespace dqp::sim {

// YAML, JSON and MovingAI files (a 4096 x 4096 MovingAI map is 16.8 MB).
inline constexpr std::size_t kMaxTextFileBytes = 32u << 20;
inline constexpr Range kRosResolution = Range::closed(0.0001, 1000);  // m per pixel
inline constexpr Range kRosOrigin = Range::closed(-1e7, 1e7);         // m


// ROS map_server: image, resolution, origin [x, y, yaw] (yaw must be 0),
// negate, occupied_thresh, free_thresh, optional mode (trinary, scale, raw).
// Image row 0 is the top (north) edge of the map.
struct RosMapHeader {
  std::string image;  // resolved against the YAML's folder
  double resolution;
  double origin_x, origin_y;
  bool negate;
  double occupied_thresh, free_thresh;
  std::string mode;
};
RosMapHeader parse_ros_yaml(const std::string& text, const std::string& yaml_path);
TruthMap ros_truth(const RosMapHeader& header, const std::string& pgm_bytes);
TruthMap load_ros_map(const std::string& yaml_path);
// Writes `truth` as a ROS map: `yaml_path` and, beside it, the same name with
// .pgm (occupied 0, free 254, unknown 205; row 0 the north edge). Throws
// InputError when a file cannot be written.
void write_ros_map(const TruthMap& truth, const std::string& yaml_path);

// MovingAI benchmark map: "type", "height H", "width W" (1..4096 each),
// "map", then H rows of W characters; '.', 'G' and 'S' are passable; 1 m
// cells; row 0 is the top.
TruthMap parse_movingai(const std::string& text, const std::string& path);
TruthMap load_movingai_map(const std::string& path);

}  // namespace dqp::sim
