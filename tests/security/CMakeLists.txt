# tests/security: the DDS Security profile of deploy/security (label "security").
#  - security.make_certs: deploy/security/make-certs.sh creates the CAs, the identities and the
#    signed governance / permissions; checks signatures and the writer rules (make_certs_test.sh).
#  - security.SecuredCell.*: cdpr-sim + cdpr-control secured in lockstep, an unauthenticated
#    participant and the "intruder" identity are kept out (secured_cell_test.cpp).
# cdpr_dds_peer (a small participant: inject / intruder / observe) is also used by tests/netns.
if(NOT TARGET cdpr::runtime_dds)
  return()
endif()

cdpr_executable(cdpr_dds_peer SOURCES cdpr_dds_peer.cpp DEPS cdpr::runtime_dds)

find_program(CDPR_OPENSSL openssl)
if(NOT CDPR_OPENSSL)
  message(STATUS "tests/security: openssl not found, security tests not registered")
  return()
endif()

add_test(NAME security.make_certs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make_certs_test.sh ${PROJECT_SOURCE_DIR}/deploy/security/make-certs.sh
                 ${CMAKE_CURRENT_BINARY_DIR}/make-certs-test)
set_tests_properties(security.make_certs PROPERTIES LABELS security TIMEOUT 300)

if(TARGET cdpr_integration_support AND TARGET cdpr-sim AND TARGET cdpr-control)
  cdpr_executable(security_tests SOURCES secured_cell_test.cpp
                  DEPS cdpr_integration_support cdpr_test_support GTest::gtest_main)
  target_compile_definitions(security_tests PRIVATE
    CDPR_MAKE_CERTS="${PROJECT_SOURCE_DIR}/deploy/security/make-certs.sh"
    CDPR_DDS_PEER="$<TARGET_FILE:cdpr_dds_peer>")
  add_dependencies(security_tests cdpr_dds_peer cdpr-sim cdpr-control)
  gtest_discover_tests(security_tests TEST_PREFIX "security." PROPERTIES LABELS security TIMEOUT 400
                       RESOURCE_LOCK cell_stack DISCOVERY_TIMEOUT 60)
endif()
