# Integration: the simulator's map sources and CLIs on real files and worlds.
add_executable(dqp_integration_tests
  test_maps.cpp
  test_worlds.cpp
  test_cli.cpp
  test_flight.cpp
  test_node_cli.cpp
  test_hostile_input.cpp
  test_hostile_tools.cpp
  test_map_fidelity.cpp
  test_dynamic_window.cpp
  test_bus_authentication.cpp
  test_movers.cpp
)
if(DQP_WITH_OMPL)
  target_sources(dqp_integration_tests PRIVATE test_ompl_peers.cpp)
endif()
# Valgrind cannot run a sanitized dqp-sim: where the sanitizers are on these
# tests do not exist; ./dqp test runs them on host-release.
if(DQP_WITH_OMPL AND NOT DQP_SANITIZE)
  target_sources(dqp_integration_tests PRIVATE test_bench_instructions.cpp)
endif()
target_link_libraries(dqp_integration_tests PRIVATE dqp_sim dqp_test_support GTest::gtest_main)
target_compile_definitions(dqp_integration_tests PRIVATE DQP_SIM_BINARY="$<TARGET_FILE:dqp-sim>"
                           DQP_NODE_BINARY="$<TARGET_FILE:dqp-node>" DQP_CAN_BINARY="$<TARGET_FILE:dqp-can>"
                           DQP_REPLAY_BINARY="$<TARGET_FILE:dqp-replay>" DQP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(dqp_integration_tests dqp-sim dqp-node dqp-can dqp-replay)
gtest_discover_tests(dqp_integration_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS integration)

# The protocol's one definition (core/protocol/messages.cpp) and the files
# made from it: docs/dqp.dbc and the table in docs/can-protocol.md.
add_test(NAME integration.dbc_and_protocol_table_match_the_definition
  COMMAND ${CMAKE_COMMAND} -DDQP_CAN=$<TARGET_FILE:dqp-can> -DDBC=${CMAKE_SOURCE_DIR}/docs/dqp.dbc
          -DDOC=${CMAKE_SOURCE_DIR}/docs/can-protocol.md -P ${CMAKE_SOURCE_DIR}/tests/protocol/check_generated.cmake)
# A third-party DBC reader decodes every message at its range limits like the codec.
find_program(DQP_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME integration.canmatrix_decodes_range_limits_like_the_codec
  COMMAND ${CMAKE_COMMAND} -E env bash -c "$<TARGET_FILE:dqp-can> example-log > example.log && ${DQP_SYSTEM_PYTHON} ${CMAKE_SOURCE_DIR}/tests/protocol/decode_with_canmatrix.py ${CMAKE_SOURCE_DIR}/docs/dqp.dbc example.log $<TARGET_FILE:dqp-can>"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(integration.dbc_and_protocol_table_match_the_definition
                     integration.canmatrix_decodes_range_limits_like_the_codec PROPERTIES LABELS integration)
