# tests/faults: the fault-injection suite (label "faults"). Every case runs the whole cell with the
# launcher behind deploy/run, injects one fault and measures the reaction; faults_table prints the
# table of every case's figures after them (a ctest fixture cleanup) and fails on an incomplete one.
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
# faults_table_reset removes the rows of an earlier run first, so the table holds this run's only;
# faults_table fails when no case wrote a row or a case had failed a check when it wrote its row.
add_test(NAME faults_table_reset COMMAND fault_tests --reset-table ${PROJECT_BINARY_DIR}/tests/integration/results/faults)
set_tests_properties(faults_table_reset PROPERTIES LABELS faults FIXTURES_SETUP fault_rows)
add_test(NAME faults_table COMMAND fault_tests --print-table ${PROJECT_BINARY_DIR}/tests/integration/results/faults)
set_tests_properties(faults_table PROPERTIES LABELS faults FIXTURES_CLEANUP fault_rows)
