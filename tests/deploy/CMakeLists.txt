# The deployment bundle as a user meets it: every command of docs/deploy.md
# run as written, the board's on an emulated Jetson (the Cortex-A57 VM
# booting Debian's arm64 systemd), with the jetson-nano build's bundle. Label
# hil: it boots a VM, one at a time like the missions.
add_test(NAME deploy.the_documented_steps_work
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_deploy_doc.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/deploy-doc)
set_tests_properties(deploy.the_documented_steps_work PROPERTIES LABELS "hil;deploy" RUN_SERIAL TRUE TIMEOUT 900)
