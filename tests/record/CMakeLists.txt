# tests/record: MCAP recording (services/recorder), ctest label "record".
#   record_unit_tests       byte-level MCAP writer/reader checks, rotation and budget, conversion
#   record_node_read_mcap   the reference @mcap/core reader + protobufjs read a file written by the
#                           C++ writer (needs `npm ci --prefix tests/record/node` once; skipped without it)
#   RecorderIntegration.*   cdpr-sim + cdpr-recorder processes (integration/recorder_integration_test.cpp)
#   RecordedRun.*           cdpr-launch --record: /log and the recording layout's topics
#                           (integration/recorded_run_integration_test.cpp)
include(GoogleTest)
if(NOT TARGET cdpr::recorder_service)
  return()
endif()

file(GLOB record_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(record_unit_tests ${record_test_sources})
target_link_libraries(record_unit_tests PRIVATE cdpr::recorder_service cdpr::mcap cdpr_test_support GTest::gtest_main)
cdpr_target_warnings(record_unit_tests)
gtest_discover_tests(record_unit_tests TEST_PREFIX "record." PROPERTIES LABELS record TIMEOUT 60 DISCOVERY_TIMEOUT 60)

cdpr_executable(record_sample_writer SOURCES sample_writer_main.cpp DEPS cdpr::recorder_service)

find_program(CDPR_NODE_EXECUTABLE node)
if(CDPR_NODE_EXECUTABLE)
  add_test(NAME record_node_read_mcap
           COMMAND ${CDPR_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/node/run_tests.mjs)
  set_tests_properties(record_node_read_mcap PROPERTIES
    LABELS record TIMEOUT 90 SKIP_RETURN_CODE 77
    ENVIRONMENT "CDPR_RECORD_SAMPLE_WRITER=$<TARGET_FILE:record_sample_writer>")
endif()

# cdpr-sim + cdpr-control + cdpr-recorder as processes (needs the integration harness).
if(TARGET cdpr_integration_support AND TARGET cdpr-sim AND TARGET cdpr-control)
  cdpr_executable(record_integration_tests
                  SOURCES integration/recorder_integration_test.cpp integration/recorded_run_integration_test.cpp
                  DEPS cdpr_integration_support cdpr::mcap cdpr::proto cdpr::foxglove_proto cdpr_test_support
                       GTest::gtest_main)
  # The recorded run (recorded_run_integration_test.cpp) is cdpr-launch --record with every service.
  add_dependencies(record_integration_tests cdpr-sim cdpr-control cdpr-recorder cdpr-launch cdpr-trajectory
                   cdpr-estimation cdpr-safety)
  gtest_discover_tests(record_integration_tests TEST_PREFIX "record_integration." PROPERTIES
                       LABELS "record;integration" TIMEOUT 240 RESOURCE_LOCK cell_stack DISCOVERY_TIMEOUT 60)
endif()
