# Hardware abstraction: the interfaces the core's callers use and their
# backends. Outside core, so OS headers are allowed here; the onboard backends
# (clock, SocketCAN, the CAN vehicle link, the planner thread) still allocate
# nothing after start-up.
find_package(Threads REQUIRED)
add_library(dqp_hal STATIC
  src/steady_clock.cpp
  src/sim_lidar.cpp
  src/can_port.cpp
  src/socketcan_port.cpp
  src/loopback_can.cpp
  src/can_vehicle_link.cpp
  src/candump.cpp
  src/plan_thread.cpp
)
target_include_directories(dqp_hal PUBLIC include)
target_link_libraries(dqp_hal PUBLIC dqp_core Threads::Threads)
target_compile_options(dqp_hal PRIVATE -Wall -Wextra -Werror)
