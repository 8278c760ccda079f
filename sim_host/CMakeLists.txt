# The host side: what runs on a workstation, never on the vehicle. It may
# allocate, throw and use the OS; it reaches the core and hal only through
# their headers (docs/architecture.md). Three parts, each its own include
# prefix:
#   host/   <dqp/host/...>   what every host program shares: checked input and
#                            output files, candump logs, InputError, the CLI11
#                            parser of the shared option declarations, main's
#                            exit codes;
#   sim/    <dqp/sim/...>    dqp-sim: worlds, truth maps, map files, the LIDAR,
#                            the quadrotor, the vehicle end of the bus, the
#                            commands, their reports and pictures;
#   tools/  <dqp/tools/...>  dqp-can and dqp-replay.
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

add_library(dqp_host STATIC host/src/candump.cpp host/src/input_file.cpp host/src/options_cli.cpp host/src/program.cpp)
target_include_directories(dqp_host PUBLIC host/include)
target_link_libraries(dqp_host PUBLIC dqp_core dqp_config dqp_hal dqp_cli11)
# Option parsing and file checks: nothing timed (see dqp_sim on -O1).
target_compile_options(dqp_host PRIVATE -Wall -Wextra -Werror $<$<CONFIG:Release>:-O1>)

# dqp-replay: a flight's bus log through the node loop, on the host. Its
# reader and comparison are a library of their own: the fuzz build fuzzes
# them (tests/fuzz/fuzz_replay.cpp).
add_library(dqp_replay STATIC tools/src/replay.cpp)
target_include_directories(dqp_replay PUBLIC tools/include)
target_link_libraries(dqp_replay PUBLIC dqp_core dqp_config dqp_host dqp_board)
target_compile_options(dqp_replay PRIVATE -Wall -Wextra -Werror)

# The map sources (files and built-in worlds): their own library, so the
# fuzz build (which builds no simulator) fuzzes the very loaders dqp-sim uses.
add_library(dqp_maps STATIC sim/src/truth_map.cpp sim/src/movers.cpp sim/src/world.cpp sim/src/map_io.cpp ${DQP_WORLDS_CPP})
target_include_directories(dqp_maps PUBLIC sim/include)
target_link_libraries(dqp_maps PUBLIC dqp_core dqp_host yaml-cpp nlohmann_json::nlohmann_json)
target_compile_options(dqp_maps PRIVATE -Wall -Wextra -Werror)
# bench --merge's reader, also fuzzed (tests/fuzz/fuzz_merge.cpp).
add_library(dqp_bench_shards STATIC sim/src/bench_shards.cpp)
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
  sim/src/svg.cpp
  sim/src/cli_common.cpp
  sim/src/cmd_plan.cpp
  sim/src/outputs.cpp
  sim/src/quadrotor.cpp
  sim/src/lidar.cpp
  sim/src/moving_world.cpp
  sim/src/bus_vehicle.cpp
  sim/src/rplidar_device.cpp
  sim/src/node_end.cpp
  sim/src/cmd_fly.cpp
  sim/src/mission_picture.cpp
  sim/src/cmd_draw_log.cpp
  sim/src/cmd_bench.cpp
  sim/src/plan_instructions.cpp
  sim/src/sim_planners.cpp
)
add_dependencies(dqp_sim dqp_source_version)
target_link_libraries(dqp_sim PUBLIC dqp_maps dqp_bench_shards dqp_core dqp_hal dqp_host yaml-cpp nlohmann_json::nlohmann_json dqp_cli11)
# The OMPL peers (benchmark only; ./dqp setup installs libompl-dev). Required
# where enabled: a host build never silently loses them.
if(DQP_WITH_OMPL)
  find_package(ompl REQUIRED)
  target_sources(dqp_sim PRIVATE sim/src/ompl_peer.cpp)
  # OMPL's headers as system headers: its warnings are not ours to fix.
  target_include_directories(dqp_sim SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  # libompl itself only: Debian's omplConfig.cmake also lists Boost's
  # development symlinks, which libompl-dev does not pull in; libompl.so
  # names its Boost runtime libraries itself.
  list(GET OMPL_LIBRARIES 0 DQP_OMPL_LIBRARY)
  target_link_libraries(dqp_sim PUBLIC ${DQP_OMPL_LIBRARY})
else()
  target_sources(dqp_sim PRIVATE sim/src/ompl_peer_absent.cpp)
endif()
target_compile_options(dqp_sim PRIVATE -Wall -Wextra -Werror)
# The commands' code (options, reports, pictures) is mostly CLI11 and
# nlohmann-json templates, whose optimisation is most of a first build;
# nothing in it is timed (plans run in the core, the LIDAR and the truth in
# dqp_maps and hal, all at the build type's level).
target_compile_options(dqp_sim PRIVATE $<$<CONFIG:Release>:-O1>)

add_executable(dqp-sim sim/src/main.cpp)
target_link_libraries(dqp-sim PRIVATE dqp_sim)
target_compile_options(dqp-sim PRIVATE -Wall -Wextra -Werror $<$<CONFIG:Release>:-O1>)

# dqp-can: DBC, documentation table, candump decoding with the core's codec.
add_executable(dqp-can tools/src/dqp_can.cpp)
target_link_libraries(dqp-can PRIVATE dqp_core dqp_host nlohmann_json::nlohmann_json)
target_compile_options(dqp-can PRIVATE -Wall -Wextra -Werror $<$<CONFIG:Release>:-O1>)  # as dqp_sim: nothing timed

add_executable(dqp-replay tools/src/dqp_replay.cpp)
target_link_libraries(dqp-replay PRIVATE dqp_replay)
target_compile_options(dqp-replay PRIVATE -Wall -Wextra -Werror $<$<CONFIG:Release>:-O1>)  # option parsing only; replay.cpp is at the build type's level
