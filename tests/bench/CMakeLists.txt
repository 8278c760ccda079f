# Microbenchmarks (Google Benchmark, Debian's libbenchmark-dev): ./dqp bench --micro.
find_package(benchmark REQUIRED)
add_executable(dqp-micro micro.cpp)
target_link_libraries(dqp-micro PRIVATE dqp_maps dqp_core benchmark::benchmark)
target_compile_options(dqp-micro PRIVATE -Wall -Wextra -Werror)
# That every benchmark runs to the end on this build (rates are read, never asserted).
add_test(NAME integration.microbenchmarks_run
  COMMAND ${CMAKE_COMMAND} -DMICRO=$<TARGET_FILE:dqp-micro> -P ${CMAKE_CURRENT_SOURCE_DIR}/check_micro.cmake)
set_tests_properties(integration.microbenchmarks_run PROPERTIES LABELS integration)
