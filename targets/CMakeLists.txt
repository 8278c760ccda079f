# One composition root per board: targets/<board>/ wires HAL backends to the
# core and builds dqp-node. targets/common holds what the boards share: the
# node process and the planner/flight options (also used by dqp-sim, which
# runs the same node loop in-process).
add_library(dqp_options STATIC common/planner_options.cpp)
target_include_directories(dqp_options PUBLIC common)
target_link_libraries(dqp_options PUBLIC dqp_core dqp_cli11)
target_compile_options(dqp_options PRIVATE -Wall -Wextra -Werror)

add_library(dqp_node_common STATIC common/node.cpp common/replay.cpp)
target_include_directories(dqp_node_common PUBLIC common)
target_link_libraries(dqp_node_common PUBLIC dqp_core dqp_hal dqp_options)
target_compile_options(dqp_node_common PRIVATE -Wall -Wextra -Werror)
add_subdirectory(${DQP_BOARD})
