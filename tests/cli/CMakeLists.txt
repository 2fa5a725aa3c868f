# Tests of the cdpr command-line tool: every tests/cli/*_test.cpp runs the real executable.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(cli_sources AND TARGET cdpr)
  add_executable(cli_tests ${cli_sources} cli_runner.cpp)
  target_include_directories(cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(cli_tests PRIVATE cdpr::core cdpr_test_support nlohmann_json::nlohmann_json
                        PNG::PNG GTest::gtest_main)
  target_compile_definitions(cli_tests PRIVATE CDPR_TOOL_PATH="$<TARGET_FILE:cdpr>")
  add_dependencies(cli_tests cdpr)
  cdpr_target_warnings(cli_tests)
  gtest_discover_tests(cli_tests PROPERTIES LABELS cli DISCOVERY_TIMEOUT 60)
endif()
