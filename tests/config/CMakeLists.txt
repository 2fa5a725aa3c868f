# Tests of the cell loader (services/runtime/src/config): label "config".
add_executable(config_tests cell_loader_test.cpp calibration_file_test.cpp)
target_link_libraries(config_tests PRIVATE cdpr::runtime_config GTest::gtest_main)
target_compile_definitions(config_tests PRIVATE CDPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cdpr_target_warnings(config_tests)
gtest_discover_tests(config_tests PROPERTIES LABELS config DISCOVERY_TIMEOUT 60)
