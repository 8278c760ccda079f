# libFuzzer targets (the `fuzz` preset: clang, ASan + UBSan + libFuzzer).
# Each runs a bounded time in ctest (label fuzz) from its seed corpus in
# tests/fuzz/corpus/<target>; `./dqp fuzz --minutes M` runs them longer.
# A crash leaves its input in build/fuzz/findings/<target>/; it then becomes
# a file of tests/fuzz/regressions/<target>/, which every run replays first.
set(DQP_FUZZ_SECONDS 15 CACHE STRING "Seconds each fuzz target runs in ctest")
# bus: the node's bus side; maps: the map file loaders (sim_host's dqp_maps);
# scan: LIDAR scans into the map; mission: the online mission; candump: bus
# log lines as the host tools read them; replay: dqp-replay's reader and
# comparison; merge: bench --merge's reader; rplidar: the node's own LIDAR's
# serial protocol and its driver.
set(dqp_fuzz_libs_bus dqp_core dqp_test_support)
set(dqp_fuzz_libs_maps dqp_maps)
set(dqp_fuzz_libs_scan dqp_core)
set(dqp_fuzz_libs_mission dqp_core)
set(dqp_fuzz_libs_candump dqp_host)
set(dqp_fuzz_libs_replay dqp_replay)
set(dqp_fuzz_libs_merge dqp_bench_shards)
set(dqp_fuzz_libs_rplidar dqp_hal)
foreach(target bus maps scan mission candump replay merge rplidar)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE ${dqp_fuzz_libs_${target}})
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz.${target}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh $<TARGET_FILE:fuzz_${target}> ${CMAKE_CURRENT_SOURCE_DIR} ${target}
            ${CMAKE_BINARY_DIR}/fuzz ${DQP_FUZZ_SECONDS})
  set_tests_properties(fuzz.${target} PROPERTIES LABELS fuzz TIMEOUT 3600)
endforeach()
