#include "node.hpp"

#include <cstdio>
#include <cstring>

#include "dqp/capacity.hpp"
#include "dqp/grid_map.hpp"
#include "dqp/planning.hpp"

namespace dqp::node {

namespace {

// All planner storage is static: its size is known at link time and shows in
// the memory report (and, later, in the per-board budgets).
GridMap g_map;
PlannerSet g_planners;
PlanOutput g_output;

void print_help(const BoardInfo& board) {
  std::printf(
      "dqp-node (%s: %s): the onboard Dynamic Q-planning planner process.\n"
      "\n"
      "usage: dqp-node [--help] [--memory]\n"
      "  --help     this text\n"
      "  --memory   print the static storage of the planner (JSON, bytes) and exit\n",
      board.name, board.description);
}

void print_memory(const BoardInfo& board) {
  std::printf(
      "{\"board\": \"%s\", \"max_cells\": %zu, \"max_path\": %zu, \"max_episodes\": %zu,\n"
      " \"grid_map_bytes\": %zu, \"q_planner_bytes\": %zu, \"refiner_bytes\": %zu, \"plan_output_bytes\": %zu,\n"
      " \"total_static_bytes\": %zu}\n",
      board.name, kMaxCells, kMaxPath, kMaxEpisodes, sizeof(g_map), sizeof(g_planners.q), sizeof(g_planners.refiner),
      sizeof(g_output), sizeof(g_map) + sizeof(g_planners) + sizeof(g_output));
}

}  // namespace

int run(const BoardInfo& board, int argc, char** argv) {
  if (argc <= 1) {
    print_help(board);
    return 0;
  }
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      print_help(board);
      return 0;
    }
    if (std::strcmp(argv[i], "--memory") == 0) {
      print_memory(board);
      return 0;
    }
    std::fprintf(stderr, "dqp-node: unknown option '%s' (try --help)\n", argv[i]);
    return 2;
  }
  return 0;
}

}  // namespace dqp::node
