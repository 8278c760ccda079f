# The deployment bundle of a board: one archive, deploy/dqp-<board>.tar.gz in
# the build tree (./dqp deploy BOARD copies it to out/deploy/), holding
# dqp-node, the board file, the systemd units, dqp-can-up, node.env,
# install.sh and the board's README. Its content is the install component
# "deploy" (cmake --install BUILD --component deploy --prefix DIR writes the
# same tree unpacked); CPack packs it, stripped, under one top folder.
# Built with the board's build (ALL): the tests unpack the very archive a
# user copies to the board.
set(DQP_PREFIX /opt/dqp)  # where install.sh puts the bundle on the board
set(deploy_src ${CMAKE_SOURCE_DIR}/targets/deploy)
set(deploy_out ${CMAKE_BINARY_DIR}/deploy)
foreach(unit dqp-node.service dqp-can.service)
  configure_file(${deploy_src}/${unit} ${deploy_out}/units/${unit} @ONLY)
endforeach()
configure_file(${deploy_src}/install.sh ${deploy_out}/install.sh @ONLY)
# The board's README: its facts from the board file, then docs/deploy.md.
file(READ ${CMAKE_SOURCE_DIR}/docs/deploy.md DQP_DEPLOY_STEPS)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/docs/deploy.md)
if(DQP_BOARD_NODE_LINK_FLAGS MATCHES "-static")
  set(DQP_BUNDLE_LINKAGE "a static program (it needs none of the board's libraries)")
else()
  set(DQP_BUNDLE_LINKAGE "a dynamic program")
endif()
configure_file(${deploy_src}/README.board.md ${deploy_out}/README.md @ONLY)

install(TARGETS dqp-node RUNTIME DESTINATION bin COMPONENT deploy)
install(PROGRAMS ${deploy_src}/dqp-can-up DESTINATION sbin COMPONENT deploy)
install(PROGRAMS ${deploy_out}/install.sh DESTINATION . COMPONENT deploy)
install(FILES ${deploy_out}/README.md DESTINATION . COMPONENT deploy)
install(FILES ${DQP_BOARD_FILE} ${deploy_src}/node.env DESTINATION share/dqp COMPONENT deploy)
install(FILES ${deploy_out}/units/dqp-node.service ${deploy_out}/units/dqp-can.service
        DESTINATION lib/systemd/system COMPONENT deploy)

set(CPACK_GENERATOR TGZ)
set(CPACK_PACKAGE_NAME dqp)
set(CPACK_PACKAGE_FILE_NAME dqp-${DQP_BOARD})
set(CPACK_PACKAGE_DIRECTORY ${deploy_out})
set(CPACK_COMPONENTS_ALL deploy)
set(CPACK_ARCHIVE_COMPONENT_INSTALL OFF)
set(CPACK_STRIP_FILES ON)
set(CPACK_OUTPUT_CONFIG_FILE ${deploy_out}/CPackConfig.cmake)
include(CPack)

# The archive's path, for the tests of every folder (the budgets read it).
set(DQP_BUNDLE ${deploy_out}/dqp-${DQP_BOARD}.tar.gz CACHE INTERNAL "the board's deployment bundle")
add_custom_command(OUTPUT ${DQP_BUNDLE}
  COMMAND ${CMAKE_CPACK_COMMAND} --config ${deploy_out}/CPackConfig.cmake -G TGZ > ${deploy_out}/cpack.log
  DEPENDS dqp-node ${deploy_src}/dqp-can-up ${deploy_src}/node.env ${deploy_out}/install.sh ${deploy_out}/README.md
          ${deploy_out}/units/dqp-node.service ${deploy_out}/units/dqp-can.service ${DQP_BOARD_FILE}
  COMMENT "Packing the deployment bundle ${DQP_BUNDLE}")
add_custom_target(dqp-bundle ALL DEPENDS ${DQP_BUNDLE})
