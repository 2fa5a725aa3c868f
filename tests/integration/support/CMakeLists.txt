# cdpr_integration_support: the harness shared by every integration test (test environment with
# its own DDS domain and partition, service ProcessSpecs, the test's DDS participant, a minimal
# drive loop / holding controller, JSON summaries). Every .cpp of this folder goes in.
file(GLOB integration_support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cdpr_integration_support STATIC ${integration_support_sources})
target_include_directories(cdpr_integration_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cdpr_integration_support PUBLIC cdpr::runtime_launch cdpr::runtime_service
                      cdpr::core_model nlohmann_json::nlohmann_json GTest::gtest)
target_compile_definitions(cdpr_integration_support PRIVATE
  CDPR_INTEGRATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CDPR_INTEGRATION_BINARY_DIR="${PROJECT_BINARY_DIR}")
cdpr_target_warnings(cdpr_integration_support)
