#pragma once
// Map files: ROS map_server (YAML + PGM, P5 and P2) and MovingAI (.map).
#include <string>

#include "truth_map.hpp"

namespace dqp::sim {

std::string read_text_file(const std::string& path);

// ROS map_server: image, resolution, origin [x, y, yaw] (yaw must be 0),
// negate, occupied_thresh, free_thresh, optional mode (trinary, scale, raw).
// Image row 0 is the top (north) edge of the map.
TruthMap load_ros_map(const std::string& yaml_path);

// MovingAI benchmark map: "type", "height H", "width W", "map", then H rows of
// W characters; '.', 'G' and 'S' are passable; 1 m cells; row 0 is the top.
TruthMap load_movingai_map(const std::string& path);

}  // namespace dqp::sim
