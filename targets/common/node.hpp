#pragma once
// The planner process shared by every board: static storage for the map and
// planners (nothing on the heap after start-up), command line, memory report.

namespace dqp::node {

struct BoardInfo {
  const char* name;         // "host", "jetson"
  const char* description;
};

int run(const BoardInfo& board, int argc, char** argv);

}  // namespace dqp::node
