# tests/e2e: the HMI in a real browser (Debian Chromium through playwright-core) against the whole
# simulated cell started by the launcher (cdpr-launch, realtime, with cdpr-gateway serving the
# built HMI). hmi_e2e_test (Google Test) starts the cell, runs the browser steps of hmi_steps.mjs
# as child processes and checks their physical effect on DDS (SimTruth, DriveState, SafetyState,
# MotionStatus). Label "e2e"; screenshots in <build>/tests/e2e/screenshots.
if(NOT TARGET cdpr_integration_support OR NOT TARGET cdpr-launch)
  message(STATUS "tests/e2e: cdpr_integration_support or cdpr-launch missing; the HMI e2e tests are not built")
  return()
endif()
find_program(CDPR_NODE_EXECUTABLE node)
if(NOT CDPR_NODE_EXECUTABLE)
  message(STATUS "tests/e2e: node not found; the HMI e2e tests are not built")
  return()
endif()

cdpr_executable(hmi_e2e_test SOURCES hmi_e2e_test.cpp
                DEPS cdpr_integration_support GTest::gtest_main)
target_compile_definitions(hmi_e2e_test PRIVATE
  CDPR_E2E_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  CDPR_E2E_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
  CDPR_E2E_NODE="${CDPR_NODE_EXECUTABLE}"
  CDPR_E2E_GCODE_DIR="${PROJECT_SOURCE_DIR}/tests/data/gcode")
# The cell the test starts, the gateway and the HMI files it serves.
foreach(dependency cdpr-launch cdpr-sim cdpr-safety cdpr-estimation cdpr-control cdpr-trajectory cdpr-gateway hmi)
  if(TARGET ${dependency})
    add_dependencies(hmi_e2e_test ${dependency})
  endif()
endforeach()
# One ctest entry: the steps share one running cell (start-up costs ~30 s on a loaded machine)
# and run in the order of the file (the e-stop last).
add_test(NAME hmi_e2e COMMAND hmi_e2e_test --gtest_brief=0)
set_tests_properties(hmi_e2e PROPERTIES LABELS e2e TIMEOUT 900 RUN_SERIAL TRUE)
