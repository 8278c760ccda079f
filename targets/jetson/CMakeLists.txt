add_executable(dqp-node main.cpp)
dqp_board_node_link(dqp-node)
target_link_libraries(dqp-node PRIVATE dqp_node_common)
target_compile_options(dqp-node PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)

include(${CMAKE_SOURCE_DIR}/targets/deploy/bundle.cmake)

# The bundle's dqp-node runs on a board whose C library is older than the
# toolchain's: here the archive is unpacked into an empty folder and its node
# run under qemu-user with no sysroot at all (no -L, no QEMU_LD_PREFIX), where
# a dynamic program finds no loader.
if(CMAKE_CROSSCOMPILING)
  find_program(DQP_QEMU_AARCH64 qemu-aarch64 REQUIRED)
  add_test(NAME deploy.the_unpacked_bundles_node_runs_with_none_of_the_boards_libraries
           COMMAND bash ${CMAKE_SOURCE_DIR}/tests/deploy/run_unpacked.sh ${DQP_BUNDLE} ${CMAKE_BINARY_DIR}/deploy/unpacked
                   ${DQP_QEMU_AARCH64} bin/dqp-node --memory)
  set_tests_properties(deploy.the_unpacked_bundles_node_runs_with_none_of_the_boards_libraries PROPERTIES
                       LABELS integration PASS_REGULAR_EXPRESSION "\"board\": \"${DQP_BOARD}\"")
endif()

# The user's command for the same archive: ./dqp deploy BOARD builds it (here
# up to date) and copies it to out/deploy/.
add_test(NAME deploy.dqp_deploy_writes_the_boards_archive COMMAND ${CMAKE_SOURCE_DIR}/dqp deploy ${DQP_BOARD})
set_tests_properties(deploy.dqp_deploy_writes_the_boards_archive PROPERTIES LABELS integration
                     PASS_REGULAR_EXPRESSION "out/deploy/dqp-${DQP_BOARD}.tar.gz [(][0-9]+ KB[)].*bin/dqp-node")
