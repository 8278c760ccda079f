# One composition root per board: targets/<board>/ wires HAL backends to the
# core and builds dqp-node. Shared node code lives in targets/common.
add_library(dqp_node_common STATIC common/node.cpp)
target_include_directories(dqp_node_common PUBLIC common)
target_link_libraries(dqp_node_common PUBLIC dqp_core dqp_hal)
target_compile_options(dqp_node_common PRIVATE -Wall -Wextra -Werror)
add_subdirectory(${DQP_BOARD})
