add_executable(dqp-node main.cpp)
dqp_board_node_link(dqp-node)
target_link_libraries(dqp-node PRIVATE dqp_node_common)
target_compile_options(dqp-node PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
