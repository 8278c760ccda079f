# The deployment bundle as a user meets it: every command of docs/deploy.md
# run as written, the board's on an emulated Jetson (the Cortex-A57 VM
# booting Debian's arm64 systemd), with the jetson-nano build's bundle. Label
# hil: it boots a VM, one at a time like the missions.
add_test(NAME deploy.the_documented_steps_work
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_deploy_doc.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/deploy-doc)
set_tests_properties(deploy.the_documented_steps_work PROPERTIES LABELS "hil;deploy" RUN_SERIAL TRUE TIMEOUT 900)

# dqp-can-up and dqp-node against a classic controller's real driver (QEMU's
# Kvaser PCI card, an SJA1000, in the x86_64 VM): the refusal a user whose
# adapter cannot do CAN FD meets, with the driver's reason.
if(DQP_BOARD STREQUAL "host")
  add_test(NAME deploy.dqp_can_up_meets_a_classic_controllers_driver
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_can_controller.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}
            ${CMAKE_BINARY_DIR}/deploy-can-controller)
  set_tests_properties(deploy.dqp_can_up_meets_a_classic_controllers_driver PROPERTIES
                       LABELS "hil;deploy" RUN_SERIAL TRUE TIMEOUT 600)
endif()
