# One composition root per board family: targets/<root>/ wires hal's
# backends to the core and builds dqp-node; its board files (<board>.board)
# hold each board's capacities and budgets (targets/board.cmake reads them).
# targets/node holds the node process every root shares (<dqp/target/...>).

# The generated <dqp/board.hpp>: this tree's board file as constants.
add_library(dqp_board INTERFACE)
target_include_directories(dqp_board INTERFACE ${CMAKE_BINARY_DIR}/generated)

# Allocation- and exception-free, like the core: dqp-node is built from these
# and the core and hal only, so the linked program references no allocator
# and no exception machinery (the heap budget checks the ELF). The flight loop
# is also held to the stack budget.
set(dqp_no_heap_flags -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
add_library(dqp_node_flight STATIC node/src/flight_loop.cpp)
target_include_directories(dqp_node_flight PUBLIC node/include)
target_link_libraries(dqp_node_flight PUBLIC dqp_core dqp_hal)
target_compile_options(dqp_node_flight PRIVATE ${dqp_no_heap_flags})
dqp_stack_report(dqp_node_flight)

# dqp-node's process: its command line (the allocation-free parser of the
# shared declarations, dqp_config), start-up, static storage, the flight.
add_library(dqp_node_common STATIC node/src/node.cpp node/src/option_parser.cpp)
target_include_directories(dqp_node_common PUBLIC node/include)
target_link_libraries(dqp_node_common PUBLIC dqp_core dqp_config dqp_hal dqp_node_flight dqp_board)
target_compile_options(dqp_node_common PRIVATE ${dqp_no_heap_flags})

add_subdirectory(${DQP_BOARD_ROOT})
