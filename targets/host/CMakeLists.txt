add_executable(dqp-node main.cpp)
target_link_libraries(dqp-node PRIVATE dqp_node_common)
target_compile_options(dqp-node PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
