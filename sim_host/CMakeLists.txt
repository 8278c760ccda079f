# dqp-sim: the host-side simulator and planning CLI. Outside the core, so it
# may allocate, throw and use the OS; it reaches the core only through its API.
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)

file(GLOB DQP_WORLD_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/worlds/*.json)
set(DQP_WORLDS_CPP ${CMAKE_CURRENT_BINARY_DIR}/builtin_worlds.cpp)
string(REPLACE ";" "|" DQP_WORLD_ARG "${DQP_WORLD_FILES}")  # one command-line argument
add_custom_command(OUTPUT ${DQP_WORLDS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${DQP_WORLDS_CPP} "-DWORLDS=${DQP_WORLD_ARG}" -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_worlds.cmake
  VERBATIM
  DEPENDS ${DQP_WORLD_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_worlds.cmake
  COMMENT "Embedding built-in worlds")

# The map sources (files and built-in worlds): their own library, so the
# fuzz build (which builds no simulator) fuzzes the very loaders dqp-sim uses.
add_library(dqp_maps STATIC src/truth_map.cpp src/world.cpp src/map_io.cpp ${DQP_WORLDS_CPP})
target_include_directories(dqp_maps PUBLIC src)
target_link_libraries(dqp_maps PUBLIC dqp_core dqp_hal dqp_options yaml-cpp nlohmann_json::nlohmann_json)
target_compile_options(dqp_maps PRIVATE -Wall -Wextra -Werror)
# bench --merge's reader, also fuzzed (tests/fuzz/fuzz_merge.cpp).
add_library(dqp_bench_shards STATIC src/bench_shards.cpp)
target_link_libraries(dqp_bench_shards PUBLIC dqp_maps nlohmann_json::nlohmann_json)
target_compile_options(dqp_bench_shards PRIVATE -Wall -Wextra -Werror)
if(DQP_FUZZ)
  return()
endif()

# The commit a report names (bench --json): checked at every build.
set(DQP_SOURCE_VERSION_CPP ${CMAKE_CURRENT_BINARY_DIR}/source_version.cpp)
add_custom_target(dqp_source_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${DQP_SOURCE_VERSION_CPP} -P ${CMAKE_CURRENT_SOURCE_DIR}/source_version.cmake
  BYPRODUCTS ${DQP_SOURCE_VERSION_CPP}
  VERBATIM)

add_library(dqp_sim STATIC
  ${DQP_SOURCE_VERSION_CPP}
  src/svg.cpp
  src/cli_common.cpp
  src/cmd_plan.cpp
  src/outputs.cpp
  src/quadrotor.cpp
  src/cmd_fly.cpp
  src/mission_picture.cpp
  src/cmd_draw_log.cpp
  src/cmd_bench.cpp
  src/plan_instructions.cpp
  src/sim_planners.cpp
)
add_dependencies(dqp_sim dqp_source_version)
target_include_directories(dqp_sim PUBLIC src)
target_link_libraries(dqp_sim PUBLIC dqp_maps dqp_bench_shards dqp_core dqp_hal dqp_options_cli yaml-cpp nlohmann_json::nlohmann_json dqp_cli11)
# The OMPL peers (benchmark only; ./dqp setup installs libompl-dev). Required
# where enabled: a host build never silently loses them.
if(DQP_WITH_OMPL)
  find_package(ompl REQUIRED)
  target_sources(dqp_sim PRIVATE src/ompl_peer.cpp)
  # OMPL's headers as system headers: its warnings are not ours to fix.
  target_include_directories(dqp_sim SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  # libompl itself only: Debian's omplConfig.cmake also lists Boost's
  # development symlinks, which libompl-dev does not pull in; libompl.so
  # names its Boost runtime libraries itself.
  list(GET OMPL_LIBRARIES 0 DQP_OMPL_LIBRARY)
  target_link_libraries(dqp_sim PUBLIC ${DQP_OMPL_LIBRARY})
else()
  target_sources(dqp_sim PRIVATE src/ompl_peer_absent.cpp)
endif()
target_compile_options(dqp_sim PRIVATE -Wall -Wextra -Werror)
# The commands' code (options, reports, pictures) is mostly CLI11 and
# nlohmann-json templates, whose optimisation is most of a first build;
# nothing in it is timed (plans run in the core, the LIDAR and the truth in
# dqp_maps and hal, all at the build type's level).
target_compile_options(dqp_sim PRIVATE $<$<CONFIG:Release>:-O1>)

add_executable(dqp-sim src/main.cpp)
target_link_libraries(dqp-sim PRIVATE dqp_sim)
target_compile_options(dqp-sim PRIVATE -Wall -Wextra -Werror $<$<CONFIG:Release>:-O1>)

# dqp-can: DBC, documentation table, candump decoding with the core's codec.
add_executable(dqp-can src/dqp_can.cpp)
target_link_libraries(dqp-can PRIVATE dqp_core dqp_hal dqp_options_cli nlohmann_json::nlohmann_json dqp_cli11)
target_compile_options(dqp-can PRIVATE -Wall -Wextra -Werror $<$<CONFIG:Release>:-O1>)  # as dqp_sim: nothing timed
