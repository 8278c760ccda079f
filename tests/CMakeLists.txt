# What the tests share: the in-memory CAN port pair (<dqp/test/...>), a
# CanPort backend for tests of whatever sits on a port, on any machine.
add_library(dqp_test_support STATIC support/src/loopback_can.cpp)
target_include_directories(dqp_test_support PUBLIC support/include)
target_link_libraries(dqp_test_support PUBLIC dqp_hal)
target_compile_options(dqp_test_support PRIVATE -Wall -Wextra -Werror)

# The fuzz preset builds the libFuzzer targets and nothing else.
if(DQP_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

# GoogleTest from Debian's sources, built with the same compiler and flags as
# the code under test (host, sanitized host, aarch64 cross).
set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
include(GoogleTest)

# Unit tests: core, and hal's portable parts (the CAN link over the loopback port), so
# they run on every board (aarch64 under qemu-user).
add_executable(dqp_unit_tests
  unit/test_static_vector_rng.cpp
  unit/test_indexed_heap.cpp
  unit/test_grid_map.cpp
  unit/test_subcell_geometry.cpp
  unit/test_refine.cpp
  unit/test_q_planner.cpp
  unit/test_complexity.cpp
  unit/test_planning.cpp
  unit/test_baselines.cpp
  unit/test_mission.cpp
  unit/test_protocol.cpp
  unit/test_node_loop.cpp
  unit/test_capacity.cpp
  unit/test_hal_can.cpp
  unit/test_hmac_sha256.cpp
  unit/test_freshness.cpp
  unit/test_authentication.cpp
  unit/test_evidence.cpp
  unit/test_reflex.cpp
  unit/test_rplidar.cpp
)
target_link_libraries(dqp_unit_tests PRIVATE dqp_core dqp_hal dqp_test_support dqp_board GTest::gtest_main)
gtest_discover_tests(dqp_unit_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 120 PROPERTIES LABELS unit)

# The core's MAC against OpenSSL's libcrypto (Debian's libssl-dev), on the
# host only: the boards have no libcrypto of their own to compare with, and
# the published vectors in dqp_unit_tests check them.
if(NOT CMAKE_CROSSCOMPILING)
  find_package(OpenSSL REQUIRED COMPONENTS Crypto)
  add_executable(dqp_crypto_reference_tests unit/test_hmac_against_openssl.cpp)
  target_link_libraries(dqp_crypto_reference_tests PRIVATE dqp_core OpenSSL::Crypto GTest::gtest_main)
  target_compile_options(dqp_crypto_reference_tests PRIVATE -Wall -Wextra -Werror)
  gtest_discover_tests(dqp_crypto_reference_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit)
endif()

# The folders' include rules (docs/architecture.md), and the check's own
# proof that it catches each kind of violation. Source only: every preset.
find_program(DQP_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME architecture.include_rules
  COMMAND ${DQP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_layers.py ${CMAKE_SOURCE_DIR})
add_test(NAME architecture.check_catches_planted_violations
  COMMAND ${DQP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_layers.py --self-test)
# No function of core, hal, targets or sim_host over 80 lines (tests aside).
add_test(NAME architecture.functions_fit_on_a_screen
  COMMAND ${DQP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/architecture/function_sizes.py ${CMAKE_SOURCE_DIR} --limit 80)
add_test(NAME architecture.function_sizes_finds_a_long_function
  COMMAND ${DQP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/architecture/function_sizes.py --self-test)
set_tests_properties(architecture.include_rules architecture.check_catches_planted_violations
                     architecture.functions_fit_on_a_screen architecture.function_sizes_finds_a_long_function
                     PROPERTIES LABELS "unit;architecture")

# Prints a digest of plans on seeded random maps: compared across architectures.
add_executable(dqp-digest digest/digest_main.cpp)
target_link_libraries(dqp-digest PRIVATE dqp_core)
# The authentication's instructions per frame (budget mac.instructions_per_frame).
add_executable(dqp-mac-cost budget/mac_cost.cpp)
target_link_libraries(dqp-mac-cost PRIVATE dqp_core)

# The per-board budgets: release builds only (a sanitizer's runtime owns the
# heap and grows every frame).
if(NOT DQP_SANITIZE)
  add_subdirectory(budget)
endif()

# The integration and HIL suites run on the host; a cross build's dqp-sim is
# for the aarch64 host-in-the-loop run (toolchains/vm/hil.sh aarch64).
if(DQP_BUILD_SIM AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(integration)
  # Host-in-the-loop and the microbenchmarks need release binaries: not in sanitized builds.
  if(NOT DQP_SANITIZE)
    add_subdirectory(hil)
    add_subdirectory(deploy)
    if(DQP_BUILD_BENCH)
      add_subdirectory(bench)
    endif()
    add_subdirectory(cluster)
  endif()
endif()

# Determinism across architectures: this tree's dqp-digest against the
# jetson-orin build's (built by the test when missing or stale), run under
# qemu-user. Label cross: ./dqp test leaves it to ./dqp test --full.
if(NOT CMAKE_CROSSCOMPILING)
  set(DQP_CROSS_DIGEST "${CMAKE_SOURCE_DIR}/build/jetson-orin/tests/dqp-digest" CACHE FILEPATH
      "aarch64 dqp-digest compared with the host's")
  find_program(DQP_QEMU_AARCH64 qemu-aarch64 REQUIRED)
  add_test(NAME integration.plans_identical_on_x86_64_and_aarch64
    COMMAND ${CMAKE_COMMAND} -DHOST=$<TARGET_FILE:dqp-digest> -DCROSS=${DQP_CROSS_DIGEST} -DQEMU=${DQP_QEMU_AARCH64}
            -DSYSROOT=/usr/aarch64-linux-gnu -DSOURCE=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/digest/compare_digest.cmake)
  set_tests_properties(integration.plans_identical_on_x86_64_and_aarch64 PROPERTIES LABELS "integration;cross" TIMEOUT 900)
endif()
