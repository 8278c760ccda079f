# One composition root per board family: targets/<root>/ wires HAL backends
# to the core and builds dqp-node; its board files (<board>.board) hold each
# board's capacities and budgets (targets/board.cmake reads them).
# targets/common holds what the boards share.

# The generated <dqp/board.hpp>: this tree's board file as constants.
add_library(dqp_board INTERFACE)
target_include_directories(dqp_board INTERFACE ${CMAKE_BINARY_DIR}/generated)

# Allocation- and exception-free, like the core: dqp-node is built from these
# and the core and hal's onboard backends only, so the linked program
# references no allocator and no exception machinery (the heap budget checks
# the ELF). The flight loop is also held to the stack budget.
set(dqp_no_heap_flags -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
add_library(dqp_node_flight STATIC common/flight_loop.cpp)
target_include_directories(dqp_node_flight PUBLIC common)
target_link_libraries(dqp_node_flight PUBLIC dqp_core dqp_hal_onboard)
target_compile_options(dqp_node_flight PRIVATE ${dqp_no_heap_flags})
dqp_stack_report(dqp_node_flight)

# The options (planner, flight, node setup), declared once, with the
# allocation-free parser and the start-up both dqp-node and dqp-replay use.
add_library(dqp_options STATIC common/planner_options.cpp common/option_parser.cpp common/node_setup.cpp
                               common/cli_report.cpp)
target_include_directories(dqp_options PUBLIC common)
target_link_libraries(dqp_options PUBLIC dqp_core)
target_compile_options(dqp_options PRIVATE ${dqp_no_heap_flags})

# dqp-node's process: start-up, static storage, the flight (one per board root).
add_library(dqp_node_common STATIC common/node.cpp)
target_include_directories(dqp_node_common PUBLIC common)
target_link_libraries(dqp_node_common PUBLIC dqp_core dqp_hal_onboard dqp_node_flight dqp_options dqp_board)
target_compile_options(dqp_node_common PRIVATE ${dqp_no_heap_flags})

# The same options through CLI11, for dqp-sim (may allocate and throw).
add_library(dqp_options_cli STATIC common/planner_options_cli.cpp)
target_link_libraries(dqp_options_cli PUBLIC dqp_options dqp_cli11)
# The CLI11 adapter: option parsing, nothing timed (see sim_host on -O1).
target_compile_options(dqp_options_cli PRIVATE -Wall -Wextra -Werror $<$<CONFIG:Release>:-O1>)

# dqp-replay: a flight's bus log through the node loop, on the host.
# Its reader and comparison are a library of their own: the fuzz build
# fuzzes them (tests/fuzz/fuzz_replay.cpp).
add_library(dqp_replay STATIC common/replay.cpp)
target_include_directories(dqp_replay PUBLIC common)
target_link_libraries(dqp_replay PUBLIC dqp_options dqp_hal dqp_board)
target_compile_options(dqp_replay PRIVATE -Wall -Wextra -Werror)
add_executable(dqp-replay common/replay_main.cpp)
target_link_libraries(dqp-replay PRIVATE dqp_replay)
target_compile_options(dqp-replay PRIVATE -Wall -Wextra -Werror)

add_subdirectory(${DQP_BOARD_ROOT})
