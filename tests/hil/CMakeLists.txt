# Host-in-the-loop (label hil): dqp-node and dqp-sim on one real SocketCAN bus
# (vcan, in a VM where this kernel has no CAN). Release builds only: the VM
# emulates the CPU about 12x slower than native, and sanitizers would add more.
# One at a time: a mission runs in real time and needs both cores.
set(DQP_HIL_OUT ${CMAKE_BINARY_DIR}/hil)
# Both missions run dqp-node under the heap budget's malloc interposer: its
# flight loop must allocate nothing (check_mission.py reads node-heap.json).
foreach(world indoor outdoor)
  add_test(NAME hil.${world}_mission_over_vcan
    COMMAND env DQP_HIL_HEAP_COUNTER=$<TARGET_FILE:dqp_heap_counter>
            bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${DQP_HIL_OUT}/${world}
            --world ${world})
  set_tests_properties(hil.${world}_mission_over_vcan PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900
                       FIXTURES_SETUP hil_${world}_log)
endforeach()
# Run through symbolic links with a --report of the caller's (run_mission.sh).
add_test(NAME hil.vehicle_state_unplugged_for_1s
  COMMAND env DQP_HIL_THROUGH_LINK=1
          bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${DQP_HIL_OUT}/unplug
          --world indoor --unplug 8,1)
set_tests_properties(hil.vehicle_state_unplugged_for_1s PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900)

# The SocketCAN backend's real error paths and traffic, on vcan in the VM.
add_executable(dqp_socketcan_tests socketcan_tests.cpp)
target_link_libraries(dqp_socketcan_tests PRIVATE dqp_hal GTest::gtest_main)
add_test(NAME hil.socketcan_backend
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_in_vm.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${DQP_HIL_OUT}/socketcan
          $<TARGET_FILE:dqp_socketcan_tests>)
set_tests_properties(hil.socketcan_backend PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 300)

# A third-party DBC reader decodes the indoor mission's bus log like the codec.
find_program(DQP_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME hil.canmatrix_decodes_the_mission_log_like_the_codec
  COMMAND ${DQP_SYSTEM_PYTHON} ${CMAKE_SOURCE_DIR}/tests/protocol/decode_with_canmatrix.py ${CMAKE_SOURCE_DIR}/docs/dqp.dbc
          ${DQP_HIL_OUT}/indoor/bus.log $<TARGET_FILE:dqp-can>)
set_tests_properties(hil.canmatrix_decodes_the_mission_log_like_the_codec PROPERTIES LABELS hil
                     FIXTURES_REQUIRED hil_indoor_log)

# The bus misbehaving (docs/node.md, "Bus faults"): each mission must still
# reach the goal, with what went wrong counted in the node's status and report.
foreach(fault drop10 corrupt5 flood2s)
  if(fault STREQUAL drop10)
    set(fault_args --bus-drop 0.1)
  elseif(fault STREQUAL corrupt5)
    set(fault_args --bus-corrupt 0.05)
  else()
    set(fault_args --bus-flood 8,2)
  endif()
  add_test(NAME hil.fault_${fault}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${DQP_HIL_OUT}/${fault}
            --world indoor ${fault_args})
  set_tests_properties(hil.fault_${fault} PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900)
endforeach()
# A rogue sender on the authenticated bus (docs/can-protocol.md,
# "Authentication"): forged go-to, state and scan, a second of forged states
# at the bus's full rate, replayed start and land; the mission must reach its
# own goal with every rogue frame counted.
add_test(NAME hil.rogue_sender_is_refused
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${DQP_HIL_OUT}/rogue
          --world indoor --bus-attack 6)
set_tests_properties(hil.rogue_sender_is_refused PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900)
add_test(NAME hil.fault_node_killed_and_restarted
  COMMAND env DQP_HIL_RESTART_NODE_AT=10 bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR}
          ${CMAKE_BINARY_DIR} ${DQP_HIL_OUT}/restart --world indoor)
set_tests_properties(hil.fault_node_killed_and_restarted PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900)

# The LIDAR on the companion computer: dqp-node reads its own RPLIDAR
# (--lidar rplidar:PTY), which the simulator plays on a pseudo-terminal
# (dqp-sim fly --rplidar-pty); no scans on the bus.
add_test(NAME hil.indoor_mission_with_the_nodes_own_rplidar_on_a_pty
  COMMAND env DQP_HIL_LIDAR=rplidar bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}
          ${DQP_HIL_OUT}/rplidar --world indoor)
set_tests_properties(hil.indoor_mission_with_the_nodes_own_rplidar_on_a_pty PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900)

# Or the node ray-casts the world itself (--lidar sim:WORLD.yaml, the ROS
# map of the world's truth that dqp-sim fly --truth-map writes).
add_test(NAME hil.indoor_mission_with_the_node_ray_casting_the_world_itself
  COMMAND env DQP_HIL_LIDAR=sim bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}
          ${DQP_HIL_OUT}/world-lidar --world indoor)
set_tests_properties(hil.indoor_mission_with_the_node_ray_casting_the_world_itself PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900)

# Among movers: the node knows the walkers of indoor-people from its scans
# alone (they live on the vehicle's side); its reflex follows them. The log
# replays exactly, as without movers.
add_test(NAME hil.indoor_people_mission_over_vcan
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${DQP_HIL_OUT}/people
          --world indoor-people --reflex-gap -1)
set_tests_properties(hil.indoor_people_mission_over_vcan PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900
                     FIXTURES_SETUP hil_people_log)
add_test(NAME hil.replay_of_the_indoor_people_log_gives_its_setpoints_exactly
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/replay_log.sh $<TARGET_FILE:dqp-replay> ${DQP_HIL_OUT}/people)
set_tests_properties(hil.replay_of_the_indoor_people_log_gives_its_setpoints_exactly PROPERTIES LABELS hil
                     FIXTURES_REQUIRED hil_people_log)

# Replay: the nominal indoor mission's log through dqp-replay gives its
# setpoint frames back, byte for byte.
add_test(NAME hil.replay_of_the_indoor_log_gives_its_setpoints_exactly
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/replay_log.sh $<TARGET_FILE:dqp-replay> ${DQP_HIL_OUT}/indoor)
set_tests_properties(hil.replay_of_the_indoor_log_gives_its_setpoints_exactly PROPERTIES LABELS hil
                     FIXTURES_REQUIRED hil_indoor_log)

# The jetson-nano bundle's dqp-node (unpacked from the archive a board gets)
# and the build's dqp-sim on their own instruction set: an emulated
# Cortex-A57 machine (qemu-system-aarch64 -M virt, Debian's arm64 kernel), the
# same mission and checks, but for the node's heap in
# flight: its dqp-node is static (the board file's node_link_flags), where
# no malloc interposer attaches; the jetson-nano build's
# budget.heap.allocations_after_startup counts it in the unit tests' flights
# under qemu-user instead.
add_test(NAME hil.aarch64_indoor_mission_in_a_cortex_a57_vm
  COMMAND env DQP_HIL_ARCH=aarch64 DQP_HIL_BUILD=${CMAKE_SOURCE_DIR}/build/jetson-nano
          DQP_HIL_BUNDLE=${CMAKE_SOURCE_DIR}/build/jetson-nano/deploy/dqp-jetson-nano.tar.gz
          bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mission.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${DQP_HIL_OUT}/aarch64-indoor
          --world indoor)
set_tests_properties(hil.aarch64_indoor_mission_in_a_cortex_a57_vm PROPERTIES LABELS hil RUN_SERIAL TRUE TIMEOUT 900)
