# Integration: the simulator's map sources and CLIs on real files and worlds.
add_executable(dqp_integration_tests
  test_maps.cpp
  test_worlds.cpp
  test_cli.cpp
  test_flight.cpp
)
target_link_libraries(dqp_integration_tests PRIVATE dqp_sim GTest::gtest_main)
target_compile_definitions(dqp_integration_tests PRIVATE DQP_SIM_BINARY="$<TARGET_FILE:dqp-sim>")
add_dependencies(dqp_integration_tests dqp-sim)
gtest_discover_tests(dqp_integration_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS integration)
