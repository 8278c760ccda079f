#pragma once
// Compile-time capacities. Each board file (targets/*/<board>.board) sets them;
// these defaults only apply when core is compiled outside the project build.
#include <cstddef>

#ifndef DQP_MAX_CELLS
#define DQP_MAX_CELLS 65536
#endif
#ifndef DQP_MAX_PATH
#define DQP_MAX_PATH 8192
#endif
#ifndef DQP_MAX_EPISODES
#define DQP_MAX_EPISODES 5000
#endif
#ifndef DQP_MAX_EPISODE_TRACE
#define DQP_MAX_EPISODE_TRACE 131072
#endif
#ifndef DQP_MAX_TREE
#define DQP_MAX_TREE 8192
#endif
#ifndef DQP_MAX_OBSTACLES
#define DQP_MAX_OBSTACLES 8192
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
}  // namespace dqp
