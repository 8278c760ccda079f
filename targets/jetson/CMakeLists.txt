add_executable(dqp-node main.cpp)
dqp_board_node_link(dqp-node)
target_link_libraries(dqp-node PRIVATE dqp_node_common)
target_compile_options(dqp-node PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)

# A static dqp-node runs on a board whose C library is older than the
# toolchain's: here, under qemu-user with no sysroot at all (no -L, no
# QEMU_LD_PREFIX), where a dynamic one finds no loader.
if(CMAKE_CROSSCOMPILING AND DQP_BOARD_NODE_LINK_FLAGS MATCHES "-static")
  find_program(DQP_QEMU_AARCH64 qemu-aarch64 REQUIRED)
  add_test(NAME node.runs_with_none_of_the_boards_libraries
           COMMAND ${CMAKE_COMMAND} -E env --unset=QEMU_LD_PREFIX ${DQP_QEMU_AARCH64} $<TARGET_FILE:dqp-node> --memory)
  set_tests_properties(node.runs_with_none_of_the_boards_libraries PROPERTIES
                       LABELS integration PASS_REGULAR_EXPRESSION "\"board\": \"${DQP_BOARD}\"")
endif()
