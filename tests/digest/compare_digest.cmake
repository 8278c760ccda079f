# Runs dqp-digest natively and the aarch64 build under qemu-user; the plans
# must be bit-identical. The aarch64 binary is the jetson-orin preset's: built
# here (that target alone) when SOURCE is given, else a missing one fails.
#   cmake -DHOST=<dqp-digest> -DCROSS=<aarch64 dqp-digest> -DQEMU=<qemu-aarch64> -DSYSROOT=<dir>
#         [-DSOURCE=<source dir>] -P compare_digest.cmake
if(DEFINED SOURCE)
  message(STATUS "building dqp-digest of the jetson-orin preset (aarch64 cross build)")
  if(NOT EXISTS "${SOURCE}/build/jetson-orin/CMakeCache.txt")
    execute_process(COMMAND ${CMAKE_COMMAND} --preset jetson-orin WORKING_DIRECTORY "${SOURCE}"
                    OUTPUT_QUIET RESULT_VARIABLE configure_rc)
    if(NOT configure_rc EQUAL 0)
      message(FATAL_ERROR "configuring jetson-orin failed (run: cmake --preset jetson-orin; ./dqp setup cross installs the cross compiler)")
    endif()
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} --build --preset jetson-orin --target dqp-digest WORKING_DIRECTORY "${SOURCE}"
                  OUTPUT_VARIABLE build_out ERROR_VARIABLE build_out RESULT_VARIABLE build_rc)
  if(NOT build_rc EQUAL 0)
    message(FATAL_ERROR "building the jetson-orin dqp-digest failed:\n${build_out}")
  endif()
endif()
if(NOT EXISTS "${CROSS}")
  message(FATAL_ERROR "aarch64 dqp-digest not found at ${CROSS}: build the jetson-orin preset first (./dqp build jetson-orin)")
endif()
execute_process(COMMAND "${HOST}" OUTPUT_VARIABLE host_out RESULT_VARIABLE host_rc)
execute_process(COMMAND "${QEMU}" -L "${SYSROOT}" "${CROSS}" OUTPUT_VARIABLE cross_out RESULT_VARIABLE cross_rc)
if(NOT host_rc EQUAL 0 OR NOT cross_rc EQUAL 0)
  message(FATAL_ERROR "dqp-digest failed: host exit ${host_rc}, aarch64 exit ${cross_rc}")
endif()
string(REGEX MATCHALL "status=0" solved "${host_out}")
list(LENGTH solved n_solved)
if(n_solved LESS 8)
  message(FATAL_ERROR "only ${n_solved} digest plans succeeded: the comparison would prove little\n${host_out}")
endif()
if(NOT host_out STREQUAL cross_out)
  message(FATAL_ERROR "plans differ between x86_64 and aarch64\n--- x86_64\n${host_out}--- aarch64\n${cross_out}")
endif()
message(STATUS "x86_64 and aarch64 plans identical (${n_solved} solved plans compared)")
