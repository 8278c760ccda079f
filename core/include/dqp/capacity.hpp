#pragma once
// Compile-time capacities, from the board file only (targets/*/<board>.board,
// read by targets/board.cmake, which passes each as a DQP_MAX_* definition).
// There are no defaults: a core built without a board is refused here.
#include <cstddef>

#if !defined(DQP_MAX_CELLS) || !defined(DQP_MAX_PATH) || !defined(DQP_MAX_EPISODES) || \
    !defined(DQP_MAX_EPISODE_TRACE) || !defined(DQP_MAX_TREE) || !defined(DQP_MAX_OBSTACLES) || \
    !defined(DQP_MAX_SCAN_BEAMS) || !defined(DQP_MAX_PLAN_STARTS) || !defined(DQP_MAX_PSO_PARTICLES)
#error "the core's capacities come from a board file: build through the project's CMake (DQP_BOARD)"
#endif

namespace dqp {
inline constexpr std::size_t kMaxCells = DQP_MAX_CELLS;
inline constexpr std::size_t kMaxPath = DQP_MAX_PATH;
inline constexpr std::size_t kMaxEpisodes = DQP_MAX_EPISODES;
inline constexpr std::size_t kMaxTree = DQP_MAX_TREE;
// Obstacles (docs/dynamic-iterations.md: groups of occupied cells up to 2 m) whose centroids the
// environment complexity keeps to measure their spacing.
inline constexpr std::size_t kMaxObstacles = DQP_MAX_OBSTACLES;
// Steps of one Q-learning episode kept for backward replay (the last ones).
inline constexpr std::size_t kMaxEpisodeTrace = DQP_MAX_EPISODE_TRACE;
// Beams of one LIDAR scan.
inline constexpr int kMaxScanBeams = DQP_MAX_SCAN_BEAMS;
// Start points one plan job offers the planner (samples of the active trajectory).
inline constexpr std::size_t kMaxPlanStarts = DQP_MAX_PLAN_STARTS;
// PSO's swarm.
inline constexpr int kMaxPsoParticles = DQP_MAX_PSO_PARTICLES;
}  // namespace dqp
