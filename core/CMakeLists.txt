# The planner core: no heap, no exceptions, no RTTI, no OS headers; Eigen
# fixed-size types only. tests/budget checks the built library for allocator
# and exception symbols.
add_library(dqp_core STATIC
  src/map/grid_map.cpp
  src/map/obstacle_objects.cpp
  src/trajectory/refine.cpp
  src/planners/complexity.cpp
  src/planners/q_planner.cpp
  src/planners/best_episode.cpp
  src/planners/q_moves.cpp
  src/planners/q_warm_start.cpp
  src/planners/planning.cpp
  src/planners/astar.cpp
  src/planners/rrt.cpp
  src/planners/pso.cpp
  src/map/scan.cpp
  src/mission/mission.cpp
  src/mission/plan_job.cpp
  src/node/node_loop.cpp
  src/node/reflex.cpp
  src/node/moving_objects.cpp
  src/protocol/messages.cpp
  src/protocol/scan_transfer.cpp
  src/protocol/authentication.cpp
  src/crypto/hmac_sha256.cpp
)
target_include_directories(dqp_core PUBLIC include)
target_link_libraries(dqp_core PUBLIC dqp_eigen)
target_compile_definitions(dqp_core PUBLIC
  EIGEN_NO_MALLOC
  # Scalar Eigen: its NEON kernels fuse multiply-adds through intrinsics that
  # -ffp-contract=off cannot reach, so aarch64 would round differently from
  # x86_64. (3-vectors gain nothing from SIMD.)
  EIGEN_DONT_VECTORIZE
  # Capacities from the board file (targets/*/<board>.board).
  DQP_MAX_CELLS=${DQP_BOARD_MAX_CELLS}
  DQP_MAX_PATH=${DQP_BOARD_MAX_PATH}
  DQP_MAX_EPISODES=${DQP_BOARD_MAX_EPISODES}
  DQP_MAX_EPISODE_TRACE=${DQP_BOARD_MAX_EPISODE_TRACE}
  DQP_MAX_TREE=${DQP_BOARD_MAX_TREE}
  DQP_MAX_OBSTACLES=${DQP_BOARD_MAX_OBSTACLES}
  DQP_MAX_SCAN_BEAMS=${DQP_BOARD_MAX_SCAN_BEAMS}
  DQP_MAX_PLAN_STARTS=${DQP_BOARD_MAX_PLAN_STARTS}
  DQP_MAX_PSO_PARTICLES=${DQP_BOARD_MAX_PSO_PARTICLES}
)
target_compile_options(dqp_core PRIVATE
  -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Wshadow -Werror
  # Same floating-point results on x86_64 and aarch64: no fused multiply-add.
  -ffp-contract=off
)
# Users of the core (tests, simulator) must round the same way when they
# recompute core results inline.
target_compile_options(dqp_core INTERFACE -ffp-contract=off)
# The board's largest-frame budget, at compile time too. Not in sanitizer
# builds: their frames carry redzones and -O0 spills (the budget is the
# release build's; the budget tests run in release trees only).
if(NOT DQP_SANITIZE)
  target_compile_options(dqp_core PRIVATE -Wframe-larger-than=${DQP_BOARD_BUDGET_STACK_LARGEST_FRAME})
endif()
dqp_stack_report(dqp_core)

# The options the node and the host programs share, declared once (names,
# help, ranges, defaults) with the start-up that turns them into a configured
# map, planner and node parameters (docs/architecture.md). No parser here:
# each program parses them its own way (dqp-node allocation-free, the host
# programs through CLI11). Allocation- and exception-free like the core; its
# one-line reasons are formatted with snprintf into the caller's buffer.
add_library(dqp_config STATIC src/config/planner_options.cpp src/config/node_setup.cpp)
target_link_libraries(dqp_config PUBLIC dqp_core)
target_compile_options(dqp_config PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Wshadow -Werror)
