# Hardware abstraction: the onboard backends of the interfaces the core is
# driven through (clock, SocketCAN port, the CAN vehicle link, the planner
# thread, the heap-watch marks, the terminal a program reports on) and the
# node's own LIDAR (the RPLIDAR protocol, a serial port, a world it ray-casts
# itself, the link that takes their sweeps). Outside core, so OS headers are allowed here; what serves only
# the simulator or the host tools lives in sim_host/ (docs/architecture.md).
#
# It allocates nothing and throws nothing: the heap budget checks its
# objects, and the stack budget reads its -fstack-usage / call-graph output.
find_package(Threads REQUIRED)
add_library(dqp_hal STATIC
  src/steady_clock.cpp
  src/can_port.cpp
  src/socketcan_port.cpp
  src/can_vehicle_link.cpp
  src/key_file.cpp
  src/plan_thread.cpp
  src/heap_watch.cpp
  src/terminal.cpp
  src/rplidar.cpp
  src/rplidar_sensor.cpp
  src/serial_port.cpp
  src/sensor_vehicle_link.cpp
  src/world_lidar.cpp
)
target_include_directories(dqp_hal PUBLIC include)
target_link_libraries(dqp_hal PUBLIC dqp_core Threads::Threads)
target_compile_options(dqp_hal PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
dqp_stack_report(dqp_hal)
