# The per-board budgets (label budget): each limit in the board file checked
# against the figure measured in this tree, with one line; each check proven
# to fail, with its limit below the actual value or, for the budgets whose
# actual is zero, on a planted violation. docs/budgets.md.
enable_language(C)
find_program(DQP_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(budget_py ${CMAKE_CURRENT_SOURCE_DIR}/budget.py)

# The malloc interposer of the heap budget, and the planted violations.
# dlsym is in the C library itself (glibc 2.34 and later): nothing to link.
add_library(dqp_heap_counter SHARED heap_counter.c)
add_library(dqp_planted_allocation OBJECT planted_allocation.cpp)
add_executable(dqp-planted-program planted_program.cpp)
add_executable(dqp-planted-heap-use planted_heap_use.cpp)
target_link_libraries(dqp-planted-heap-use PRIVATE dqp_hal)

# Instruction counts per replan: measured on the host (callgrind), read by
# every board's timing budget.
if(CMAKE_CROSSCOMPILING OR NOT DQP_BUILD_SIM)
  set(DQP_HOST_INSTRUCTIONS "${CMAKE_SOURCE_DIR}/build/host-release/budget/instructions.json" CACHE FILEPATH
      "instructions per replan of the reference scenarios (the host-release budget tests write it)")
  set(instructions "${DQP_HOST_INSTRUCTIONS}")
else()
  set(instructions "${CMAKE_BINARY_DIR}/budget/instructions.json")
endif()

if(CMAKE_CROSSCOMPILING)
  set(emulator "[\"qemu-aarch64\", \"-L\", \"/usr/aarch64-linux-gnu\"]")
else()
  set(emulator "[]")
endif()
if(DQP_BUILD_SIM AND NOT CMAKE_CROSSCOMPILING)
  set(sim "$<TARGET_FILE:dqp-sim>")
else()
  set(sim "")
endif()
set(build_info ${CMAKE_BINARY_DIR}/budget/build-info.json)
file(GENERATE OUTPUT ${build_info} CONTENT "{
 \"board\": \"${DQP_BOARD}\",
 \"board_file\": \"${DQP_BOARD_FILE}\",
 \"node\": \"$<TARGET_FILE:dqp-node>\",
 \"bundle\": \"${DQP_BUNDLE}\",
 \"emulator\": ${emulator},
 \"readelf\": \"${CMAKE_READELF}\", \"nm\": \"${CMAKE_NM}\", \"objdump\": \"${CMAKE_OBJDUMP}\",
 \"stack_dirs\": [\"${CMAKE_BINARY_DIR}/core/CMakeFiles/dqp_core.dir\", \"${CMAKE_BINARY_DIR}/hal/CMakeFiles/dqp_hal.dir\",
                \"${CMAKE_BINARY_DIR}/targets/CMakeFiles/dqp_node_flight.dir\"],
 \"onboard_archives\": [\"$<TARGET_FILE:dqp_core>\", \"$<TARGET_FILE:dqp_hal>\", \"$<TARGET_FILE:dqp_node_flight>\"],
 \"node_objects\": [\"$<JOIN:$<TARGET_OBJECTS:dqp-node>,\", \">\", \"$<TARGET_FILE:dqp_node_common>\", \"$<TARGET_FILE:dqp_config>\"],
 \"unit_tests\": [\"$<TARGET_FILE:dqp_unit_tests>\"],
 \"heap_test\": \"NodeLoop.AMissionOnThePlannerThreadTakesNoHeap\",
 \"heap_counter\": \"$<TARGET_FILE:dqp_heap_counter>\",
 \"sim\": \"${sim}\",
 \"instructions\": \"${instructions}\"
}
")

if(DQP_BUILD_SIM AND NOT CMAKE_CROSSCOMPILING)
  # With the aarch64/x86_64 instruction ratio of the planning code, measured
  # on the Jetson builds' dqp-digest (./dqp test builds them first).
  add_library(dqp_qemu_insn_count MODULE qemu_insn_count.c)
  find_program(DQP_QEMU_X86_64 qemu-x86_64 REQUIRED)
  add_test(NAME budget.instructions_per_replan_of_the_reference_scenarios
    COMMAND ${DQP_PYTHON} ${budget_py} instructions --sim $<TARGET_FILE:dqp-sim> --source ${CMAKE_SOURCE_DIR}
            --out ${instructions} --plugin $<TARGET_FILE:dqp_qemu_insn_count> --digest host=$<TARGET_FILE:dqp-digest>
            --digest jetson-nano=${CMAKE_SOURCE_DIR}/build/jetson-nano/tests/dqp-digest
            --digest jetson-orin=${CMAKE_SOURCE_DIR}/build/jetson-orin/tests/dqp-digest
            --mac-cost host=$<TARGET_FILE:dqp-mac-cost>
            --mac-cost jetson-nano=${CMAKE_SOURCE_DIR}/build/jetson-nano/tests/dqp-mac-cost
            --mac-cost jetson-orin=${CMAKE_SOURCE_DIR}/build/jetson-orin/tests/dqp-mac-cost)
  set_tests_properties(budget.instructions_per_replan_of_the_reference_scenarios PROPERTIES
                       LABELS budget TIMEOUT 1200 FIXTURES_SETUP dqp_instructions)
endif()

# One check and one proof per budget the board file names.
file(STRINGS ${DQP_BOARD_FILE} board_lines REGEX "^budget\\.")
foreach(line IN LISTS board_lines)
  string(REGEX REPLACE "^budget\\.([a-z0-9_.]+).*$" "\\1" name "${line}")
  add_test(NAME budget.${name} COMMAND ${DQP_PYTHON} ${budget_py} check ${name} --build-info ${build_info})
  set_tests_properties(budget.${name} PROPERTIES LABELS budget TIMEOUT 600)
  if(name MATCHES "^(replan_ms|loop_step_ms|refine_ms|update_instructions|mac)\\.")
    set_tests_properties(budget.${name} PROPERTIES FIXTURES_REQUIRED dqp_instructions)
  endif()
  if(name MATCHES "^heap\\.")
    continue()  # actual 0: proven on planted violations below
  endif()
  if(name MATCHES "^glibc\\." AND DQP_BOARD_NODE_LINK_FLAGS MATCHES "-static")
    continue()  # a static dqp-node needs none: proven on a planted dynamic program below
  endif()
  add_test(NAME budget.${name}.fails_below_its_actual COMMAND ${DQP_PYTHON} ${budget_py} prove ${name} --build-info ${build_info})
  set_tests_properties(budget.${name}.fails_below_its_actual PROPERTIES LABELS budget TIMEOUT 600)
  if(name MATCHES "^(replan_ms|loop_step_ms|refine_ms|update_instructions|mac)\\.")
    set_tests_properties(budget.${name}.fails_below_its_actual PROPERTIES FIXTURES_REQUIRED dqp_instructions)
  endif()
endforeach()

# A board whose dqp-node is static: the glibc check on a program of the same
# toolchain linked dynamically (its C library start-up needs the toolchain's
# glibc, newer than the board's) must print its OVER line.
if(DQP_BOARD_NODE_LINK_FLAGS MATCHES "-static")
  add_test(NAME budget.glibc.newest_symbol.catches_a_planted_dynamic_program
    COMMAND ${DQP_PYTHON} ${budget_py} check glibc.newest_symbol --build-info ${build_info}
            "--override=node=\"$<TARGET_FILE:dqp-planted-program>\"")
  set_tests_properties(budget.glibc.newest_symbol.catches_a_planted_dynamic_program
                       PROPERTIES LABELS budget TIMEOUT 300 PASS_REGULAR_EXPRESSION "OVER BUDGET")
endif()

# The heap budgets' planted violations: each check must print its OVER line.
add_test(NAME budget.heap.symbols.catches_a_planted_allocation
  COMMAND ${DQP_PYTHON} ${budget_py} check heap.symbols --build-info ${build_info}
          "--override=onboard_archives=[\"$<TARGET_OBJECTS:dqp_planted_allocation>\"]")
add_test(NAME budget.heap.symbols.catches_a_planted_allocating_program
  COMMAND ${DQP_PYTHON} ${budget_py} check heap.symbols --build-info ${build_info}
          "--override=node=\"$<TARGET_FILE:dqp-planted-program>\"")
add_test(NAME budget.heap.allocations_after_startup.catches_a_planted_allocation
  COMMAND ${DQP_PYTHON} ${budget_py} check heap.allocations_after_startup --build-info ${build_info}
          "--override=unit_tests=[\"$<TARGET_FILE:dqp-planted-heap-use>\"]" "--override=sim=\"\"")
set_tests_properties(budget.heap.symbols.catches_a_planted_allocation budget.heap.symbols.catches_a_planted_allocating_program
                     budget.heap.allocations_after_startup.catches_a_planted_allocation
                     PROPERTIES LABELS budget TIMEOUT 300 PASS_REGULAR_EXPRESSION "OVER BUDGET")
