# tests/integration: real processes (cdpr-sim and the other services) on loopback DDS, label
# "integration". Every *_test.cpp of this folder goes into the executable integration_tests (no
# edit needed to add a test); the shared harness is cdpr_integration_support (support/). Each test
# runs in its own process (gtest_discover_tests) with its own domain and partition, so ctest -j is safe;
# the tests that run several cell processes share the lock cell_stack so that on a small machine two
# whole cells never compete for the cores (ctest still runs unit tests beside them).
if(NOT TARGET cdpr::runtime_launch OR NOT TARGET cdpr::sim_service OR NOT TARGET cdpr::trajectory_service)
  return()
endif()

add_subdirectory(support)

file(GLOB integration_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(integration_test_sources)
  cdpr_executable(integration_tests SOURCES ${integration_test_sources}
                  DEPS cdpr_integration_support cdpr::sim_service cdpr::trajectory_service cdpr::core cdpr::runtime_calibration
                       cdpr_test_support
                       GTest::gtest_main)
  # The service executables the tests start (those that exist in this tree).
  foreach(service cdpr-sim cdpr-control cdpr-trajectory cdpr-estimation cdpr-safety cdpr-launch cdpr-gateway cdpr)
    if(TARGET ${service})
      add_dependencies(integration_tests ${service})
    endif()
  endforeach()
  gtest_discover_tests(integration_tests PROPERTIES LABELS integration TIMEOUT 180 RESOURCE_LOCK cell_stack
                       DISCOVERY_TIMEOUT 60)
endif()
