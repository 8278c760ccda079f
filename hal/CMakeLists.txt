# Hardware abstraction: the interfaces the core's callers use and their
# backends. Outside core, so OS headers are allowed here.
#
# dqp_hal_onboard: what dqp-node flies with (clock, SocketCAN, the CAN
# vehicle link, the planner thread, the heap-watch marks). It allocates
# nothing and throws nothing: the heap budget checks its objects, and the
# stack budget reads its -fstack-usage / call-graph output.
# dqp_hal: the rest, for host tools and tests (simulated LIDAR, loopback
# port, candump files): these may allocate.
find_package(Threads REQUIRED)
add_library(dqp_hal_onboard STATIC
  src/steady_clock.cpp
  src/can_port.cpp
  src/socketcan_port.cpp
  src/can_vehicle_link.cpp
  src/plan_thread.cpp
  src/heap_watch.cpp
)
target_include_directories(dqp_hal_onboard PUBLIC include)
target_link_libraries(dqp_hal_onboard PUBLIC dqp_core Threads::Threads)
target_compile_options(dqp_hal_onboard PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
dqp_stack_report(dqp_hal_onboard)

add_library(dqp_hal STATIC
  src/sim_lidar.cpp
  src/loopback_can.cpp
  src/candump.cpp
  src/input_file.cpp
)
target_link_libraries(dqp_hal PUBLIC dqp_hal_onboard)
target_compile_options(dqp_hal PRIVATE -Wall -Wextra -Werror)
