# tests/firststart: what a new user meets first (label "firststart"): deploy/run --help before any
# build, a product-only configuration without tests, the HMI built with Debian bookworm's Node 18.
if(TARGET cdpr-launch)
  add_test(NAME firststart.help_and_product_configuration
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/first_start_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}
                   $<TARGET_FILE:cdpr-launch>)
  set_tests_properties(firststart.help_and_product_configuration PROPERTIES LABELS firststart TIMEOUT 300)
endif()
if(TARGET hmi)
  add_test(NAME firststart.hmi_builds_with_debian_node18
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hmi_node18_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(firststart.hmi_builds_with_debian_node18 PROPERTIES LABELS firststart TIMEOUT 600)
endif()
