cmake_minimum_required(VERSION 3.25)
project(dqp VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Which board this tree is built for: targets/*/<board>.board holds its
# capacities and budgets and names its composition root (targets/<root>/).
set(DQP_BOARD "host" CACHE STRING "Board: host, jetson-nano or jetson-orin (targets/*/<board>.board)")
set_property(CACHE DQP_BOARD PROPERTY STRINGS host jetson-nano jetson-orin)
option(DQP_BUILD_SIM "Build the host simulator dqp-sim (needs yaml-cpp, nlohmann-json, CLI11)" ON)
option(DQP_BUILD_BENCH "Build Google Benchmark benchmarks" ON)
option(DQP_WITH_OMPL "OMPL planners as benchmark peers in dqp-sim (needs libompl-dev)" ON)
option(DQP_SANITIZE "Build everything with ASan + UBSan" OFF)
option(DQP_FUZZ "Build only the libFuzzer targets (clang; tests/fuzz)" OFF)
# Off: no tests, so no GoogleTest, Google Benchmark, valgrind or qemu needed
# (./dqp fly and ./dqp plan build only the simulator).
option(DQP_TESTS "Build the tests and benchmarks (tests/)" ON)

if(DQP_FUZZ)
  # Coverage feedback from the code under test, not only the fuzz target.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(DQP_SANITIZE)
  # vptr checks need RTTI, which the core is built without.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(targets/board.cmake)
dqp_read_board(${DQP_BOARD})

# Eigen is header-only and architecture independent: the host copy serves the
# cross builds too, so look outside the cross sysroot.
find_path(EIGEN3_INCLUDE_DIR signature_of_eigen3_matrix_library
  PATHS /usr/include/eigen3 PATH_SUFFIXES eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)
add_library(dqp_eigen INTERFACE)
target_include_directories(dqp_eigen SYSTEM INTERFACE ${EIGEN3_INCLUDE_DIR})

# CLI11 is header-only too. Its headers sit in /usr/include/CLI; a cross
# build must not put the host's /usr/include on its path, so it gets a
# folder holding only CLI/.
find_path(DQP_CLI11_DIR CLI/CLI.hpp PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
set(DQP_CLI11_INCLUDE ${CMAKE_BINARY_DIR}/cli11-include)
file(MAKE_DIRECTORY ${DQP_CLI11_INCLUDE})
file(CREATE_LINK ${DQP_CLI11_DIR}/CLI ${DQP_CLI11_INCLUDE}/CLI SYMBOLIC)
add_library(dqp_cli11 INTERFACE)
target_include_directories(dqp_cli11 SYSTEM INTERFACE ${DQP_CLI11_INCLUDE})

enable_testing()

add_subdirectory(core)
add_subdirectory(hal)
add_subdirectory(targets)
if(DQP_BUILD_SIM OR DQP_FUZZ)
  add_subdirectory(sim_host)  # the fuzz build takes only its map loaders
endif()
if(DQP_TESTS OR DQP_FUZZ)
  add_subdirectory(tests)
endif()
