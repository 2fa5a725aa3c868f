# tests/report: `cdpr report` (services/tools/cmd_report.cpp), ctest label "report".
#   report_browser_charts  synthetic recording -> cdpr report -> headless Chromium (playwright-core)
#                          checks every chart; screenshot in <build>/tests/report/output/ (needs
#                          `npm ci --prefix tests/report/node` once and /usr/bin/chromium; skipped without)
if(NOT TARGET cdpr::recorder_service OR NOT TARGET cdpr)
  return()
endif()

cdpr_executable(report_sample_writer SOURCES report_sample_writer.cpp DEPS cdpr::recorder_service)

find_program(CDPR_NODE_EXECUTABLE node)
if(CDPR_NODE_EXECUTABLE)
  add_test(NAME report_browser_charts
           COMMAND ${CDPR_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/node/check_report.mjs)
  set_tests_properties(report_browser_charts PROPERTIES
    LABELS report TIMEOUT 120 SKIP_RETURN_CODE 77
    ENVIRONMENT "CDPR_REPORT_OUT_DIR=${CMAKE_CURRENT_BINARY_DIR}/output;CDPR_REPORT_SAMPLE_WRITER=$<TARGET_FILE:report_sample_writer>;CDPR_EXECUTABLE=$<TARGET_FILE:cdpr>")
endif()
