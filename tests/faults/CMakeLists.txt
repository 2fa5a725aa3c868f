# tests/faults: the fault-injection suite (label "faults"). Every case runs the whole cell with the
# launcher behind deploy/run, injects one fault and measures the reaction; faults_table prints the
# table of every case's figures after them (a ctest fixture cleanup).
if(NOT TARGET cdpr_integration_support OR NOT TARGET cdpr-launch)
  return()
endif()
cdpr_executable(fault_tests SOURCES fault_suite_test.cpp fault_scenario.cpp
                DEPS cdpr_integration_support cdpr_test_support GTest::gtest)
target_include_directories(fault_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
foreach(service cdpr-sim cdpr-control cdpr-trajectory cdpr-estimation cdpr-safety cdpr-launch)
  if(TARGET ${service})
    add_dependencies(fault_tests ${service})
  endif()
endforeach()
gtest_discover_tests(fault_tests PROPERTIES LABELS faults TIMEOUT 600 FIXTURES_REQUIRED fault_rows RESOURCE_LOCK cell_stack
                     DISCOVERY_TIMEOUT 60)
add_test(NAME faults_table COMMAND fault_tests --print-table ${PROJECT_BINARY_DIR}/tests/integration/results/faults)
set_tests_properties(faults_table PROPERTIES LABELS faults FIXTURES_CLEANUP fault_rows)
