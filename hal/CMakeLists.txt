# Hardware abstraction: the interfaces the core's callers use and their
# backends. Outside core, so OS headers are allowed here.
add_library(dqp_hal STATIC src/steady_clock.cpp src/sim_lidar.cpp)
target_include_directories(dqp_hal PUBLIC include)
target_link_libraries(dqp_hal PUBLIC dqp_core)
target_compile_options(dqp_hal PRIVATE -Wall -Wextra -Werror)
