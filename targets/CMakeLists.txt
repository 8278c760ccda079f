# One composition root per board: targets/<board>/ wires HAL backends to the
# core and builds dqp-node. targets/common holds what the boards share: the
# node process and the planner/flight options (also used by dqp-sim, which
# runs the same node loop in-process).
add_library(dqp_options STATIC common/planner_options.cpp)
target_include_directories(dqp_options PUBLIC common)
target_link_libraries(dqp_options PUBLIC dqp_core dqp_cli11)
target_compile_options(dqp_options PRIVATE -Wall -Wextra -Werror)

# The generated <dqp/board.hpp>: this tree's board file as constants.
add_library(dqp_board INTERFACE)
target_include_directories(dqp_board INTERFACE ${CMAKE_BINARY_DIR}/generated)

# The node's flight loop: allocation- and exception-free, like the core (the
# heap and stack budgets read its object and call graph).
add_library(dqp_node_flight STATIC common/flight_loop.cpp)
target_include_directories(dqp_node_flight PUBLIC common)
target_link_libraries(dqp_node_flight PUBLIC dqp_core dqp_hal_onboard)
target_compile_options(dqp_node_flight PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
dqp_stack_report(dqp_node_flight)

# Start-up (command line, checks: may allocate and throw) and replay.
add_library(dqp_node_common STATIC common/node.cpp common/replay.cpp)
target_include_directories(dqp_node_common PUBLIC common)
target_link_libraries(dqp_node_common PUBLIC dqp_core dqp_hal dqp_node_flight dqp_options dqp_board)
target_compile_options(dqp_node_common PRIVATE -Wall -Wextra -Werror)
add_subdirectory(${DQP_BOARD_ROOT})
