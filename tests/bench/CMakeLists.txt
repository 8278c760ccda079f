# Microbenchmarks (Google Benchmark, Debian's libbenchmark-dev): ./dqp bench --micro.
find_package(benchmark REQUIRED)
add_executable(dqp-micro micro.cpp)
target_link_libraries(dqp-micro PRIVATE dqp_maps dqp_core benchmark::benchmark)
target_compile_options(dqp-micro PRIVATE -Wall -Wextra -Werror)
# That every benchmark runs to the end on this build (rates are read, never asserted).
add_test(NAME integration.microbenchmarks_run
  COMMAND ${CMAKE_COMMAND} -DMICRO=$<TARGET_FILE:dqp-micro> -P ${CMAKE_CURRENT_SOURCE_DIR}/check_micro.cmake)
set_tests_properties(integration.microbenchmarks_run PROPERTIES LABELS integration)
# The paper's spline study (docs/results.md) runs end to end and prints its
# rows; a short run here (3 PSO seeds), the documented one with 100.
add_test(NAME integration.spline_study_runs
  COMMAND ${CMAKE_COMMAND} -E env bash -c "${DQP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/spline_study.py $<TARGET_FILE:dqp-sim> --reps 3 > spline.md && test $(grep -cE '^[|] (small|large) ' spline.md) -eq 10"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(integration.spline_study_runs PROPERTIES LABELS integration)
# docs/results.md's script runs every campaign and renders the page: a quick
# run (2 seeds, no OMPL peers) that checks the page, the documented one with 100.
add_test(NAME integration.results_page_renders
  COMMAND ${CMAKE_COMMAND} -E env bash -c "rm -rf results-quick && ${DQP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/results.py run $<TARGET_FILE:dqp-sim> $<TARGET_FILE:dqp-micro> results-quick --quick && ${DQP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/results.py render results-quick results-quick.md && test $(grep -c '^## ' results-quick.md) -eq 8"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(integration.results_page_renders PROPERTIES LABELS integration TIMEOUT 600)
