# tests/netns: the cell across three network namespaces joined by a bridge (label "netns").
# Needs root (or CAP_SYS_ADMIN + CAP_NET_ADMIN); skips (return code 77) where namespaces are not
# permitted. Uses cdpr_dds_peer (tests/security) as the observer on the drives / observer hosts.
if(NOT TARGET cdpr_dds_peer OR NOT TARGET cdpr-sim OR NOT TARGET cdpr-control)
  return()
endif()

add_test(NAME netns.cell_across_hosts
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_cell_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:cdpr_dds_peer> romp)
set_tests_properties(netns.cell_across_hosts PROPERTIES LABELS netns TIMEOUT 300 SKIP_RETURN_CODE 77 RESOURCE_LOCK cell_stack)
