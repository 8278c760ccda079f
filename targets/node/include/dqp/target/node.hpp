#pragma once
// The planner process shared by every board: command line, static storage for
// the map and planners (nothing on the heap after start-up), the SocketCAN
// port, the planner thread, and the one event loop that steps the core's node
// loop. See docs/node.md.

namespace dqp::node {

struct BoardInfo {
  const char* name;         // the board file's name: "host", "jetson-nano", "jetson-orin"
  const char* description;
};

int run(const BoardInfo& board, int argc, char** argv);

}  // namespace dqp::node
